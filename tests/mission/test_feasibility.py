"""Flatness feasibility: thrust, tilt and rates against analytic cases; the least slow-down."""

from __future__ import annotations

import math

import pytest

from mission.feasibility import Limits, check_trajectory, flat_quantities, max_path_speed, violation
from mission.trajectory import TimeScaled, point_to_point, through_waypoints

G = 9.81


def test_hover_needs_weight_and_no_tilt():
    t, tilt, rate, r = flat_quantities((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 0.3, 1.5, G)
    assert t == pytest.approx(1.5 * G) and tilt == 0.0 and rate == 0.0 and r == pytest.approx(0.3)


@pytest.mark.parametrize("a", [1.0, 4.0, 9.81])
def test_steady_horizontal_acceleration_tilts_by_atan_a_over_g(a):
    t, tilt, _, _ = flat_quantities((a, 0.0, 0.0), (0.0, 0.0, 0.0), 0.0, 2.0, G)
    assert tilt == pytest.approx(math.atan2(a, G)) and t == pytest.approx(2.0 * math.hypot(a, G))


def test_climbing_acceleration_raises_thrust():
    t, tilt, _, _ = flat_quantities((0.0, 0.0, -2.0), (0.0, 0.0, 0.0), 0.0, 1.0, G)  # up is −z
    assert t == pytest.approx(G + 2.0) and tilt == 0.0


def test_circle_body_rate_is_the_angular_speed_of_the_thrust_direction():
    # On a horizontal circle at angular speed w, the thrust direction turns at w about the
    # vertical with a tilt θ = atan(r w²/g): |ḃ₃| = w sin θ.
    r, w = 3.0, 1.2
    a = r * w * w
    acc = (-a, 0.0, 0.0)  # at the angle 0, centripetal
    jerk = (0.0, -a * w, 0.0)
    _, tilt, rate, _ = flat_quantities(acc, jerk, 0.0, 1.0, G)
    assert rate == pytest.approx(w * math.sin(tilt))


def test_feasible_trajectory_is_left_alone():
    lim = Limits(mass_kg=1.0, max_thrust_n=30.0)
    v = check_trajectory(point_to_point((0, 0, -2), (10, 0, -2), max_speed_m_s=2.0), lim)
    assert v.feasible and v.time_scale == 1.0 and v.reason is None


def test_too_fast_trajectory_gets_the_least_time_scale_that_fits():
    lim = Limits(mass_kg=1.0, max_thrust_n=30.0, max_tilt_rad=math.radians(20.0))
    traj = through_waypoints([(0, 0, -2), (10, 0, -2), (10, 10, -2), (0, 10, -2)], cruise_speed_m_s=12.0)
    v = check_trajectory(traj, lim)
    assert v.feasible and v.time_scale > 1.0 and "tilt" in v.reason
    assert v.peaks.tilt_rad <= lim.usable_tilt_rad
    # minimal: a little faster breaks the limit again
    assert violation(check_trajectory(TimeScaled(traj, v.time_scale * 0.98), lim).peaks, lim) is not None or \
        check_trajectory(TimeScaled(traj, v.time_scale * 0.98), lim).time_scale > 1.0


def test_a_vehicle_that_cannot_hover_is_refused():
    v = check_trajectory(point_to_point((0, 0, 0), (1, 0, 0)), Limits(mass_kg=3.0, max_thrust_n=25.0))
    assert not v.feasible and "cannot hover" in v.reason


def test_path_speed_limit_from_curvature():
    lim = Limits(mass_kg=1.0, max_thrust_n=30.0, max_tilt_rad=math.radians(30.0), margin=1.0)
    v = max_path_speed(0.5, lim)
    assert v * v * 0.5 == pytest.approx(G * math.tan(math.radians(30.0)))
    assert max_path_speed(0.0, lim) == math.inf
