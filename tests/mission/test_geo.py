"""NED ↔ WGS-84: exact ECEF conversion against independent oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mission.geo import A_M, E2, GeoPoint, ecef_from_geodetic, geodetic_from_ecef, geodetic_from_ned, ned_from_geodetic

HOMES = [GeoPoint(lat_deg=47.3977418, lon_deg=8.5455939, alt_amsl_m=488.0),
         GeoPoint(lat_deg=-33.9, lon_deg=151.2, alt_amsl_m=10.0),
         GeoPoint(lat_deg=0.0, lon_deg=-179.99, alt_amsl_m=0.0),
         GeoPoint(lat_deg=78.2, lon_deg=15.6, alt_amsl_m=100.0)]


@pytest.mark.parametrize("home", HOMES)
def test_round_trip_ned_geodetic_is_sub_millimetre_over_kilometres(home):
    rng = np.random.default_rng(1)
    for ned in rng.uniform(-5000.0, 5000.0, size=(50, 3)):
        lat, lon, alt = geodetic_from_ned(tuple(ned), home)
        back = ned_from_geodetic(lat, lon, alt, home)
        assert np.allclose(back, ned, atol=1e-6)


def test_north_offset_matches_the_meridian_arc():
    # Given home on the equator, 1e-3 degrees north: the meridian radius of curvature
    # M = a(1−e²)/(1−e² sin²φ)^1.5 at φ = 0 gives the arc length.
    home = GeoPoint(lat_deg=0.0, lon_deg=0.0, alt_amsl_m=0.0)
    d = 1e-4
    n, e, down = ned_from_geodetic(d, 0.0, 0.0, home)
    m = A_M * (1 - E2)
    assert n == pytest.approx(m * math.radians(d), rel=1e-6)
    assert abs(e) < 1e-9 and down > 0  # the ellipsoid curves away below the tangent plane


def test_east_offset_and_altitude_sign():
    home = HOMES[0]
    _, e, d = ned_from_geodetic(home.lat_deg, home.lon_deg + 1e-5, home.alt_amsl_m + 10.0, home)
    nrad = A_M / math.sqrt(1 - E2 * math.sin(math.radians(home.lat_deg)) ** 2)
    assert e == pytest.approx((nrad + home.alt_amsl_m) * math.cos(math.radians(home.lat_deg)) * math.radians(1e-5), rel=1e-5)
    assert d == pytest.approx(-10.0, abs=1e-6)


def test_ecef_inverse_is_exact():
    for lat, lon, alt in [(47.0, 8.0, 500.0), (-89.9, 0.0, 1.0), (89.99, 10.0, 0.0), (0.0, 180.0, -50.0)]:
        lat2, lon2, alt2 = geodetic_from_ecef(*ecef_from_geodetic(lat, lon, alt))
        assert lat2 == pytest.approx(lat, abs=1e-10) and alt2 == pytest.approx(alt, abs=1e-6)
        assert math.cos(math.radians(lon2 - lon)) == pytest.approx(1.0)


def test_bad_home_is_refused():
    with pytest.raises(ValueError, match="lat_deg"):
        GeoPoint(lat_deg=91.0, lon_deg=0.0)
