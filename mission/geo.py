"""NED ↔ WGS-84 geodetic coordinates about a home point: exact, through ECEF.

The local frame is the tangent plane at ``home`` (x north, y east, z down, metres), and
the conversion is the exact rotation of ECEF differences (no flat-earth approximation):
``ned = R_ned_ecef(home) · (ecef(p) − ecef(home))``. The inverse uses Bowring's method
refined by a few fixed-point iterations, good to well below a millimetre anywhere near the
surface. Altitudes are ellipsoidal heights, which we call AMSL (the simulator has no geoid).

Plain floats throughout (this runs per telemetry message).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

# WGS-84
A_M = 6378137.0
F = 1.0 / 298.257223563
E2 = F * (2.0 - F)
B_M = A_M * (1.0 - F)
EP2 = (A_M * A_M - B_M * B_M) / (B_M * B_M)


@dataclass(frozen=True, slots=True, kw_only=True)
class GeoPoint:
    lat_deg: float
    lon_deg: float
    alt_amsl_m: float = 0.0

    def __post_init__(self) -> None:
        if not (math.isfinite(self.lat_deg) and -90.0 <= self.lat_deg <= 90.0):
            raise ValueError(f"lat_deg must be in [-90, 90], got {self.lat_deg}")
        if not (math.isfinite(self.lon_deg) and -180.0 <= self.lon_deg <= 180.0):
            raise ValueError(f"lon_deg must be in [-180, 180], got {self.lon_deg}")
        if not math.isfinite(self.alt_amsl_m):
            raise ValueError("alt_amsl_m must be finite")


def ecef_from_geodetic(lat_deg: float, lon_deg: float, alt_m: float) -> tuple[float, float, float]:
    lat, lon = math.radians(lat_deg), math.radians(lon_deg)
    sl, cl = math.sin(lat), math.cos(lat)
    n = A_M / math.sqrt(1.0 - E2 * sl * sl)
    return ((n + alt_m) * cl * math.cos(lon), (n + alt_m) * cl * math.sin(lon), (n * (1.0 - E2) + alt_m) * sl)


def geodetic_from_ecef(x: float, y: float, z: float) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_m) from ECEF metres."""
    lon = math.atan2(y, x)
    p = math.hypot(x, y)
    if p < 1e-9:  # on the axis
        lat = math.copysign(math.pi / 2, z)
        return math.degrees(lat), math.degrees(lon), abs(z) - B_M
    theta = math.atan2(z * A_M, p * B_M)
    lat = math.atan2(z + EP2 * B_M * math.sin(theta) ** 3, p - E2 * A_M * math.cos(theta) ** 3)
    for _ in range(3):  # refine (Bowring is already ~µm; this makes it exact to rounding)
        sl = math.sin(lat)
        n = A_M / math.sqrt(1.0 - E2 * sl * sl)
        alt = p / math.cos(lat) - n if abs(lat) < math.radians(80.0) else z / sl - n * (1.0 - E2)
        lat = math.atan2(z, p * (1.0 - E2 * n / (n + alt)))
    sl = math.sin(lat)
    n = A_M / math.sqrt(1.0 - E2 * sl * sl)
    alt = p / math.cos(lat) - n if abs(lat) < math.radians(80.0) else z / sl - n * (1.0 - E2)
    return math.degrees(lat), math.degrees(lon), alt


def _rot(home: GeoPoint) -> tuple[float, float, float, float]:
    lat, lon = math.radians(home.lat_deg), math.radians(home.lon_deg)
    return math.sin(lat), math.cos(lat), math.sin(lon), math.cos(lon)


def ned_from_geodetic(lat_deg: float, lon_deg: float, alt_amsl_m: float, home: GeoPoint) -> tuple[float, float, float]:
    """NED metres of a geodetic point relative to ``home``."""
    hx, hy, hz = ecef_from_geodetic(home.lat_deg, home.lon_deg, home.alt_amsl_m)
    px, py, pz = ecef_from_geodetic(lat_deg, lon_deg, alt_amsl_m)
    dx, dy, dz = px - hx, py - hy, pz - hz
    sl, cl, so, co = _rot(home)
    north = -sl * co * dx - sl * so * dy + cl * dz
    east = -so * dx + co * dy
    down = -cl * co * dx - cl * so * dy - sl * dz
    return north, east, down


def geodetic_from_ned(pos_ned_m: tuple[float, float, float], home: GeoPoint) -> tuple[float, float, float]:
    """(lat_deg, lon_deg, alt_amsl_m) of a NED position relative to ``home``."""
    n, e, d = pos_ned_m
    sl, cl, so, co = _rot(home)
    dx = -sl * co * n - so * e - cl * co * d
    dy = -sl * so * n + co * e - cl * so * d
    dz = cl * n - sl * d
    hx, hy, hz = ecef_from_geodetic(home.lat_deg, home.lon_deg, home.alt_amsl_m)
    return geodetic_from_ecef(hx + dx, hy + dy, hz + dz)
