"""Path pieces built from mission runs: arc length of the waypoints and curvature vs brute force,
the speed plan covering the path exactly, stops and reversals."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mission.feasibility import Limits
from mission.paths import MotionMode
from quadsitl.guidance.paths import PathRun, _integrate, build_path_piece, cruise_segments

LIM = Limits(mass_kg=1.0, max_thrust_n=30.0)
PTS = ((0.0, 0.0, -3.0), (5.0, 2.0, -3.0), (10.0, 0.0, -3.5), (15.0, -3.0, -3.0), (20.0, 0.0, -3.0))


def brute_arc(curve, lam_end, n=20000):
    lam0 = curve.param_range[0]
    lams = np.linspace(lam0, lam_end, n)
    pts = np.array([curve.derivs(lam, 0)[0] for lam in lams])
    return float(np.sum(np.linalg.norm(np.diff(pts, axis=0), axis=1)))


def test_waypoint_marks_are_the_arc_length_to_each_waypoint():
    piece = build_path_piece(PathRun(kind="spline", points=PTS, seqs=(1, 2, 3, 4, 5)), speed_m_s=2.0, profile=(),
                             yaw_profile=None, lim=LIM, acc_m_s2=1.0)
    curve = piece.curve
    # brute force: densest sample nearest to each waypoint, arc length by polyline
    lams = np.linspace(*curve.param_range, 4001)
    samples = np.array([curve.derivs(lam, 0)[0] for lam in lams])
    for (_, t), p in zip(piece.reached, PTS):
        k = int(np.argmin(np.linalg.norm(samples - np.array(p), axis=1)))
        assert np.linalg.norm(samples[k] - p) < 0.02  # the spline passes through its waypoints
        s_brute = brute_arc(curve, lams[k])
        # the nominal speed plan passes the mark at time t: check s(t) = mark
        assert s_at(piece, t) == pytest.approx(s_brute, abs=0.02)


def s_at(piece, t):
    """Exact ∫₀ᵗ v dt of the piecewise-constant speed profile TFL is given."""
    edges = [0.0] + [b for b in piece.speed.breaks_s if b < t] + [t]
    return sum(piece.speed.at(0.5 * (a + b)) * (b - a) for a, b in zip(edges[:-1], edges[1:]))


def test_cruise_plan_covers_exactly_the_length_and_ends_at_rest():
    for length, v, acc in [(30.0, 3.0, 1.5), (2.0, 3.0, 1.5), (0.5, 2.0, 1.0)]:
        segs = cruise_segments(length, v, acc)
        assert sum(sp * d for sp, d in segs) == pytest.approx(length)
        assert segs[-1][0] < segs[len(segs) // 2][0] and max(sp for sp, _ in segs) <= v + 1e-12


def test_speed_plan_of_an_open_path_ends_with_point_stabilisation_at_the_end():
    piece = build_path_piece(PathRun(kind="spline", points=PTS, seqs=(1, 2, 3, 4, 5), hold_s=2.0), speed_m_s=2.0,
                             profile=(), yaw_profile=None, lim=LIM, acc_m_s2=1.0)
    assert piece.s_end_m == pytest.approx(piece.length_m)
    assert s_at(piece, piece.t_motion_s) == pytest.approx(piece.length_m, abs=1e-6)
    ref = piece.ref(piece.t_motion_s + 0.1, 50.0)
    assert ref.motion.mode is MotionMode.POINT and ref.motion.target_s_m == pytest.approx(piece.length_m)
    assert piece.duration_s == pytest.approx(piece.t_motion_s + 2.0 + 3.0)  # hold + settle
    assert math.dist(piece.end_pos_ned_m, PTS[-1]) < 1e-6


def test_profile_with_stop_and_reverse_returns_to_the_start():
    segs = [(1.0, 5.0), (0.0, 3.0), (-1.0, None)]
    t_end, s_end = _integrate(segs, closed=False, length_m=20.0, laps=1.0)
    assert (t_end, s_end) == (pytest.approx(13.0), pytest.approx(0.0))
    # forward only, open-ended: runs to the end of the path
    assert _integrate([(2.0, None)], False, 20.0, 1.0) == (pytest.approx(10.0), pytest.approx(20.0))
    # a finite profile stops where it ends
    assert _integrate([(1.0, 4.0)], False, 20.0, 1.0) == (pytest.approx(4.0), pytest.approx(4.0))


def test_closed_loop_is_recognised_and_flown_one_lap():
    loop = PTS[:4] + (PTS[0],)
    piece = build_path_piece(PathRun(kind="spline", points=loop, seqs=(1, 2, 3, 4, 5)), speed_m_s=2.0, profile=(),
                             yaw_profile=None, lim=LIM, acc_m_s2=1.0)
    assert piece.curve.closed
    assert piece.s_end_m == pytest.approx(piece.length_m)
    assert math.dist(piece.end_pos_ned_m, PTS[0]) < 1e-6
    assert piece.length_m == pytest.approx(brute_arc(piece.curve, piece.curve.param_range[1]), rel=1e-4)


def test_circle_curvature_slows_the_speed_to_the_tilt_limit():
    piece = build_path_piece(PathRun(kind="circle", points=((0.0, 0.0, -3.0),), seqs=(1,), radius_m=2.0, turns=2.0),
                             speed_m_s=9.0, profile=(), yaw_profile=None, lim=LIM, acc_m_s2=1.0)
    v_allow = math.sqrt(9.81 * math.tan(LIM.usable_tilt_rad) / 0.5)
    assert piece.peak_speed_m_s == pytest.approx(v_allow)
    assert piece.s_end_m == pytest.approx(2 * 2 * math.pi * 2.0)
    assert piece.notes and "curvature" in piece.notes[0]


def test_max_curvature_agrees_with_menger_curvature_of_dense_samples():
    from mission.paths import WaypointSpline
    from quadsitl.guidance.paths import _max_curvature

    curve = WaypointSpline(waypoints_ned_m=PTS)
    lams = np.linspace(*curve.param_range, 20001)
    p = np.array([curve.derivs(lam, 0)[0] for lam in lams])
    a, b, c = p[:-2], p[1:-1], p[2:]
    ab, bc, ca = (np.linalg.norm(x, axis=1) for x in (b - a, c - b, a - c))
    area2 = np.linalg.norm(np.cross(b - a, c - a), axis=1)
    menger = 2.0 * area2 / (ab * bc * ca)  # 4·area/(abc), area2 = 2·area
    assert _max_curvature(curve, curve.length_m) == pytest.approx(float(menger.max()), rel=2e-3)
