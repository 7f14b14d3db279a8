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


def _scalar_peaks(traj, alpha: float, lim: Limits, n: int):
    """The per-sample loop the column form replaced (what ``peaks`` must equal, bit for bit)."""
    sp = ac = tmax = tilt = rate = yr = 0.0
    tmin = math.inf
    d = traj.duration_s
    for k in range(n + 1):
        r = traj.sample(d * k / n)
        k1 = 1.0 / alpha
        k2, k3 = k1 * k1, k1 * k1 * k1
        aa = tuple(a * k2 for a in r.acc_ned_m_s2)
        t, th, rt, y = flat_quantities(aa, tuple(j * k3 for j in r.jerk_ned_m_s3), r.yaw_rate_rad_s * k1,
                                       lim.mass_kg, lim.gravity_m_s2)
        sp = max(sp, math.sqrt(sum(v**2 for v in r.vel_ned_m_s)) * k1)
        ac = max(ac, math.sqrt(aa[0] ** 2 + aa[1] ** 2 + aa[2] ** 2))
        tmax, tmin, tilt, rate, yr = max(tmax, t), min(tmin, t), max(tilt, th), max(rate, rt), max(yr, abs(y))
    return (sp, ac, tmax, tmin, tilt, rate, yr)


@pytest.mark.parametrize("alpha", [1.0, 1.7, 6.0])
def test_column_peaks_equal_the_per_sample_loop(alpha):
    from mission.feasibility import _Samples

    lim = Limits(mass_kg=1.5, max_thrust_n=30.0)
    pts = [(0.0, 0.0, -2.0), (4.0, 1.0, -3.0), (5.0, 6.0, -2.5), (-1.0, 4.0, -4.0), (0.0, 0.0, -2.0)]
    trajs = [through_waypoints(pts, cruise_speed_m_s=4.0, yaws_rad=[0.0, None, 1.0, None, 2.0]),
             point_to_point((0.0, 0.0, 0.0), (3.0, -2.0, -5.0), max_speed_m_s=3.0, yaw_goal_rad=2.0)]
    for traj in trajs:
        s = _Samples(traj, 0.04)
        n = len(s.yaw_rate) - 1
        p = s.peaks(alpha, lim)
        got = (p.speed_m_s, p.acc_m_s2, p.thrust_max_n, p.thrust_min_n, p.tilt_rad, p.rate_rad_s, p.yaw_rate_rad_s)
        assert got == _scalar_peaks(traj, alpha, lim, n)
        # a trajectory without the columns' fast path (sampled one time at a time) agrees too
        slow = _Samples(TimeScaled(traj, 1.0), 0.04).peaks(alpha, lim)
        assert slow == p


def test_eval_many_equals_eval_and_a_pickled_channel_samples_the_same():
    import pickle

    import numpy as np

    traj = through_waypoints([(0.0, 0.0, -1.0), (3.0, 2.0, -2.0), (6.0, -1.0, -1.5), (9.0, 0.0, -1.0)],
                             cruise_speed_m_s=3.0)
    ts = np.linspace(-0.5, traj.duration_s + 0.5, 997)
    for order in range(5):
        many = traj.x.eval_many(ts, order)
        assert [float(v) for v in many] == [traj.x.eval(float(t))[order] for t in ts]
        back = traj.x.eval_many(ts[::-1], order)  # unsorted times: one at a time, same values
        assert [float(v) for v in back] == [traj.x.eval(float(t))[order] for t in ts[::-1]]
    copy = pickle.loads(pickle.dumps(traj))
    assert [copy.sample(float(t)) for t in ts] == [traj.sample(float(t)) for t in ts]
