"""Analytic references (mission/analytic_trajectories.py, built by mission/trajectory_specs.py):
exact derivatives against finite differences."""

from __future__ import annotations

import math

import pytest

from mission.trajectory_specs import trajectory_from_spec
from qsconfig import SchemaError

SPECS = {
    "helix-heading": {"kind": "helix", "center_ned_m": [1.0, -2.0, -3.0], "radius_m": 2.0,
                      "climb_m_s": 0.3, "omega_rad_s": 0.5, "yaw": "heading"},
    "helix-ramped": {"kind": "helix", "center_ned_m": [0.0, 0.0, 0.0], "radius_m": 2.0,
                     "climb_m_s": 0.3, "omega_rad_s": -0.5, "ramp_s": 4.0, "yaw": "heading"},
    "circle-fixed": {"kind": "circle", "center_ned_m": [0.0, 0.0, -2.0], "radius_m": 1.5,
                     "omega_rad_s": 1.0, "yaw": 0.3},
    "figure8": {"kind": "figure8", "center_ned_m": [0.0, 0.0, -2.0], "half_length_m": 3.0,
                "width_m": 2.0, "omega_rad_s": 0.6, "yaw": "heading"},
    "figure8-ramped": {"kind": "figure8", "center_ned_m": [0.0, 0.0, -2.0], "half_length_m": 3.0,
                       "width_m": 2.0, "omega_rad_s": 0.6, "ramp_s": 4.0, "yaw": "heading"},
    "waypoints": {"kind": "waypoints", "points_ned_m": [[0, 0, -1], [3, 1, -2], [3, 4, -2]],
                  "speed_m_s": 1.0, "yaws_rad": [0.0, 3.0, -3.0]},
}


def _fd(f, t, h):
    return (f(t + h) - f(t - h)) / (2 * h)


@pytest.mark.parametrize("name", sorted(SPECS))
def test_derivatives_match_finite_differences(name):
    traj = trajectory_from_spec(SPECS[name])
    h = 1e-5
    # times inside ramps and segments, away from segment joins
    for t in (0.7, 1.9, 3.3, 5.1, 8.4):
        r = traj.sample(t)
        chain = [
            (lambda s: traj.sample(s).pos_ned_m, r.vel_ned_m_s),
            (lambda s: traj.sample(s).vel_ned_m_s, r.acc_ned_m_s2),
            (lambda s: traj.sample(s).acc_ned_m_s2, r.jerk_ned_m_s3),
            (lambda s: traj.sample(s).jerk_ned_m_s3, r.snap_ned_m_s4),
        ]
        for f, d in chain:
            for i in range(3):
                fd = _fd(lambda s, f=f, i=i: f(s)[i], t, h)
                assert fd == pytest.approx(d[i], rel=1e-5, abs=1e-6), (name, t, i)
        yaw_fd = _fd(lambda s: math.sin(traj.sample(s).yaw_rad), t, h) / math.cos(r.yaw_rad)
        assert yaw_fd == pytest.approx(r.yaw_rate_rad_s, rel=1e-5, abs=1e-6)
        assert _fd(lambda s: traj.sample(s).yaw_rate_rad_s, t, h) == pytest.approx(r.yaw_acc_rad_s2, rel=1e-5, abs=1e-6)


def test_heading_follows_velocity():
    traj = trajectory_from_spec(SPECS["helix-heading"])
    for t in (0.0, 2.0, 7.0):
        r = traj.sample(t)
        assert math.atan2(r.vel_ned_m_s[1], r.vel_ned_m_s[0]) == pytest.approx(r.yaw_rad)
        assert r.yaw_rate_rad_s == pytest.approx(0.5)


def test_ramped_helix_starts_at_rest_and_is_smooth_at_ramp_end():
    traj = trajectory_from_spec(SPECS["helix-ramped"])
    r0 = traj.sample(0.0)
    assert r0.pos_ned_m == pytest.approx((2.0, 0.0, 0.0))
    for v in (r0.vel_ned_m_s, r0.acc_ned_m_s2, r0.jerk_ned_m_s3, r0.snap_ned_m_s4):
        assert v == pytest.approx((0.0, 0.0, 0.0), abs=1e-12)
    a, b = traj.sample(4.0 - 1e-9), traj.sample(4.0 + 1e-9)
    for fa, fb in zip((a.pos_ned_m, a.vel_ned_m_s, a.acc_ned_m_s2, a.jerk_ned_m_s3, a.snap_ned_m_s4),
                      (b.pos_ned_m, b.vel_ned_m_s, b.acc_ned_m_s2, b.jerk_ned_m_s3, b.snap_ned_m_s4)):
        assert fa == pytest.approx(fb, abs=1e-6)
    assert traj.sample(10.0).vel_ned_m_s[2] == pytest.approx(-0.3)


def test_waypoints_stop_at_each_point():
    traj = trajectory_from_spec(SPECS["waypoints"])
    t1 = 630 / 256 * math.dist((0, 0, -1), (3, 1, -2))
    r = traj.sample(t1)
    assert r.pos_ned_m == pytest.approx((3.0, 1.0, -2.0))
    assert r.vel_ned_m_s == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    peak = max(math.hypot(*traj.sample(t1 * k / 50).vel_ned_m_s) for k in range(51))
    assert peak == pytest.approx(1.0, rel=1e-3)


def test_step_jumps_at_its_time():
    traj = trajectory_from_spec({"kind": "step", "start_ned_m": [0, 0, -2], "target_ned_m": [5, 0, -2], "t_step_s": 2.0})
    assert traj.sample(1.99).pos_ned_m == (0, 0, -2)
    assert traj.sample(2.0).pos_ned_m == (5, 0, -2)


def test_delay_holds_the_start():
    traj = trajectory_from_spec(dict(SPECS["helix-heading"], delay_s=3.0))
    assert traj.sample(1.0).pos_ned_m == traj.sample(3.0).pos_ned_m
    assert traj.sample(1.0).vel_ned_m_s == (0.0, 0.0, 0.0)


@pytest.mark.parametrize(
    ("spec", "key"),
    [
        ({"kind": "spiral"}, "reference.kind"),
        ({"kind": "helix", "center_ned_m": [0, 0], "radius_m": 1, "omega_rad_s": 1}, "reference.center_ned_m"),
        ({"kind": "helix", "center_ned_m": [0, 0, 0], "radius_m": -1, "omega_rad_s": 1}, "reference"),
        ({"kind": "helix", "center_ned_m": [0, 0, 0], "radius_m": 1, "omega_rad_s": 1, "yaw": "north"}, "reference.yaw"),
        ({"kind": "circle", "center_ned_m": [0, 0, 0], "radius_m": 1, "omega_rad_s": 1, "climb_m_s": 1}, "reference.climb_m_s"),
        ({"kind": "hover", "pos_ned_m": [0, 0, 0], "colour": 1}, "reference.colour"),
        ({"kind": "waypoints", "points_ned_m": [[0, 0, 0], [1, 0, 0]]}, "reference"),
    ],
)
def test_bad_specs_name_the_key(spec, key):
    with pytest.raises(SchemaError) as exc:
        trajectory_from_spec(spec)
    assert exc.value.key_path == key


TAKEOFF = {"kind": "sequence", "segments": [
    {"kind": "waypoints", "points_ned_m": [[2, 0, 0], [2, 0, -2]], "segment_s": [4.0],
     "yaw_rad": math.pi / 2, "delay_s": 2.0},
    {"kind": "helix", "center_ned_m": [0, 0, -2], "radius_m": 2, "climb_m_s": 0.3,
     "omega_rad_s": 0.5, "ramp_s": 3.0, "yaw": "heading"},
]}


def test_sequence_plays_pieces_in_turn_and_is_smooth_at_the_join():
    traj = trajectory_from_spec(TAKEOFF)
    assert traj.sample(1.0).pos_ned_m == (2, 0, 0)
    assert traj.sample(6.0).pos_ned_m == pytest.approx((2.0, 0.0, -2.0))
    assert traj.sample(20.0).vel_ned_m_s[2] == pytest.approx(-0.3)
    h = 1e-5
    for t in (6.0 - 1e-3, 6.0 + 1e-3):  # derivatives stay exact across the join
        r = traj.sample(t)
        fd = (traj.sample(t + h).jerk_ned_m_s3[2] - traj.sample(t - h).jerk_ned_m_s3[2]) / (2 * h)
        assert fd == pytest.approx(r.snap_ned_m_s4[2], abs=1e-5)


def test_sequence_refuses_a_jump_at_a_join():
    bad = {"kind": "sequence", "segments": [
        {"kind": "waypoints", "points_ned_m": [[2, 0, 0], [2, 0, -2]], "segment_s": [4.0], "yaw_rad": 0.0},
        {"kind": "helix", "center_ned_m": [0, 0, -2], "radius_m": 2, "omega_rad_s": 0.5, "yaw": "heading"},
    ]}
    with pytest.raises(SchemaError) as exc:
        trajectory_from_spec(bad)
    assert exc.value.key_path == "reference.segments[1]"
    assert "velocity jumps" in exc.value.reason


def test_sequence_needs_finite_pieces_before_the_last():
    bad = {"kind": "sequence", "segments": [{"kind": "hover", "pos_ned_m": [0, 0, -1]}, {"kind": "hover", "pos_ned_m": [0, 0, -1]}]}
    with pytest.raises(SchemaError) as exc:
        trajectory_from_spec(bad)
    assert exc.value.key_path == "reference.segments[0]"
