"""Trajectories: waypoints at the asked times, rest at the ends, C⁴ across joins, limits."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mission.primitives import SMOOTHSTEP9_PEAK_RATE
from mission.trajectory import Hold, Sequence, TimeScaled, TrajectoryError, point_to_point, through_waypoints


def derivs(ref):
    return [ref.pos_ned_m, ref.vel_ned_m_s, ref.acc_ned_m_s2, ref.jerk_ned_m_s3, ref.snap_ned_m_s4]


def peak_speed(traj, n=4000):
    return max(math.hypot(*traj.sample(traj.duration_s * k / n).vel_ned_m_s) for k in range(n + 1))


def test_point_to_point_is_rest_to_rest_and_respects_the_speed_limit():
    tr = point_to_point((1.0, 2.0, -3.0), (11.0, -4.0, -8.0), max_speed_m_s=2.5, yaw_start_rad=0.1, yaw_goal_rad=3.0)
    for t in (0.0, tr.duration_s):
        r = tr.sample(t)
        for d in derivs(r)[1:]:
            assert np.allclose(d, 0.0, atol=1e-9)
        assert r.yaw_rate_rad_s == pytest.approx(0.0, abs=1e-9)
    assert tr.sample(0.0).pos_ned_m == pytest.approx((1.0, 2.0, -3.0))
    assert tr.sample(tr.duration_s).pos_ned_m == pytest.approx((11.0, -4.0, -8.0))
    assert tr.sample(tr.duration_s).yaw_rad == pytest.approx(3.0)
    assert peak_speed(tr) == pytest.approx(2.5, rel=1e-4)  # the limit is met, not undershot


def test_point_to_point_derivatives_are_those_of_the_polynomial():
    # Oracle: finite differences of the sampled position agree with the analytic derivatives.
    tr = point_to_point((0.0, 0.0, 0.0), (4.0, 3.0, -2.0), max_speed_m_s=1.0)
    h = 1e-4
    for t in np.linspace(0.3, tr.duration_s - 0.3, 7):
        for k in range(1, 5):
            lo, hi = derivs(tr.sample(t - h))[k - 1], derivs(tr.sample(t + h))[k - 1]
            fd = [(b - a) / (2 * h) for a, b in zip(lo, hi)]
            assert np.allclose(fd, derivs(tr.sample(t))[k], atol=1e-5 * 10**k)


def test_yaw_goes_the_short_way_round():
    tr = point_to_point((0, 0, 0), (0, 0, 0), yaw_start_rad=math.radians(170), yaw_goal_rad=math.radians(-170))
    assert tr.sample(tr.duration_s).yaw_rad == pytest.approx(math.radians(190))
    assert tr.duration_s == pytest.approx(math.radians(20) * SMOOTHSTEP9_PEAK_RATE / math.radians(60))


SQUARE = [(0.0, 0.0, -5.0), (10.0, 0.0, -5.0), (10.0, 10.0, -6.0), (0.0, 10.0, -5.0), (0.0, 0.0, -5.0)]


def test_waypoints_are_passed_at_the_asked_times():
    times = [0.0, 6.0, 11.0, 17.0, 25.0]
    tr = through_waypoints(SQUARE, times_s=times)
    for t, p in zip(times, SQUARE):
        assert tr.sample(t).pos_ned_m == pytest.approx(p, abs=1e-9)
    assert tr.duration_s == 25.0


@pytest.mark.parametrize("order", [1, 2, 3, 4])
def test_derivatives_are_continuous_across_joins(order):
    tr = through_waypoints(SQUARE, cruise_speed_m_s=3.0)
    scale = max(abs(c) for t in np.linspace(0, tr.duration_s, 200) for c in derivs(tr.sample(t))[order])
    for t in tr.knots_s[1:-1]:
        before, after = derivs(tr.sample(t - 1e-9))[order], derivs(tr.sample(t + 1e-9))[order]
        assert np.allclose(before, after, atol=1e-6 * max(scale, 1.0))
        # also the yaw channel (ψ, ψ̇, ψ̈ are all the controller sees)
        b, a = tr.sample(t - 1e-9), tr.sample(t + 1e-9)
        assert b.yaw_acc_rad_s2 == pytest.approx(a.yaw_acc_rad_s2, abs=1e-6)


def test_leg_starts_and_ends_at_rest():
    tr = through_waypoints(SQUARE, cruise_speed_m_s=3.0)
    for t in (0.0, tr.duration_s):
        for d in derivs(tr.sample(t))[1:]:
            assert np.allclose(d, 0.0, atol=1e-8)


def test_speed_allocation_meets_the_cruise_speed():
    tr = through_waypoints(SQUARE, cruise_speed_m_s=3.0)
    assert peak_speed(tr) == pytest.approx(3.0, rel=2e-3)


def test_yaw_faces_the_direction_of_travel_at_the_waypoints():
    tr = through_waypoints(SQUARE, cruise_speed_m_s=2.0)
    for t in tr.knots_s[1:-1]:
        r = tr.sample(t)
        heading = math.atan2(r.vel_ned_m_s[1], r.vel_ned_m_s[0])
        assert math.cos(r.yaw_rad - heading) == pytest.approx(1.0, abs=1e-9)


def test_given_yaw_is_met_at_its_waypoint():
    tr = through_waypoints(SQUARE[:3], cruise_speed_m_s=2.0, yaws_rad=[0.0, math.radians(45), None])
    assert math.cos(tr.sample(tr.knots_s[1]).yaw_rad - math.radians(45)) == pytest.approx(1.0)


def test_holds_stop_between_legs_in_a_sequence():
    leg1 = through_waypoints(SQUARE[:3], cruise_speed_m_s=2.0)
    hold = Hold(pos_ned_m=SQUARE[2], yaw_rad=leg1.sample(leg1.duration_s).yaw_rad, duration_s=3.0)
    leg2 = through_waypoints(SQUARE[2:], cruise_speed_m_s=2.0, yaw_start_rad=hold.yaw_rad)
    seq = Sequence([leg1, hold, leg2])
    t_hold = leg1.duration_s
    for t in np.linspace(t_hold, t_hold + 3.0, 7):
        r = seq.sample(t)
        assert r.pos_ned_m == pytest.approx(SQUARE[2]) and math.hypot(*r.vel_ned_m_s) < 1e-8
    assert seq.sample(seq.duration_s + 10.0).pos_ned_m == pytest.approx(SQUARE[-1])


def test_time_scaling_slows_every_derivative_consistently():
    tr = through_waypoints(SQUARE, cruise_speed_m_s=3.0)
    slow = TimeScaled(tr, 2.0)
    assert slow.duration_s == pytest.approx(2 * tr.duration_s)
    r, s = tr.sample(4.0), slow.sample(8.0)
    assert s.pos_ned_m == r.pos_ned_m
    for k in range(1, 5):
        assert np.allclose(derivs(s)[k], np.array(derivs(r)[k]) / 2.0**k)


def test_bad_input_is_refused():
    with pytest.raises(TrajectoryError, match="coincide"):
        through_waypoints([(0, 0, 0), (0, 0, 0), (1, 0, 0)])
    with pytest.raises(TrajectoryError, match="increase"):
        through_waypoints(SQUARE[:3], times_s=[0.0, 2.0, 1.0])
    with pytest.raises(TrajectoryError, match="two"):
        through_waypoints([(0, 0, 0)])
