"""Paths: derivatives, projection and arc length against brute force; spline smoothness;
PathReference from a scenario mapping, with key-path errors."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mission.paths import (
    Circle,
    Helix,
    Line,
    MotionMode,
    PiecewiseProfile,
    PolyGraph,
    WaypointSpline,
    YawMode,
    frame,
    path_reference_from_spec,
    project,
)
from qsconfig import SchemaError

CURVES = {
    "line": Line(origin_ned_m=(1.0, 2.0, -3.0), direction_ned=(1.0, -2.0, 0.5)),
    "circle": Circle(center_ned_m=(0.0, 0.0, -2.0), radius_m=5.0, clockwise=False, start_angle_rad=0.4),
    "helix": Helix(center_ned_m=(0.0, 1.0, -2.0), radius_m=4.0, climb_per_turn_m=3.0),
    "paper": PolyGraph(coeffs=(0.0, -0.6, 0.11, -0.006, 1e-4), z_m=-3.0, x_range_m=(-10.0, 40.0)),
    "spline_open": WaypointSpline(waypoints_ned_m=((0, 0, -2), (5, 0, -2), (9, 4, -3), (9, 10, -3), (3, 12, -2))),
    "spline_closed": WaypointSpline(waypoints_ned_m=((0, 0, -2), (10, 0, -2), (12, 8, -4), (2, 10, -3)), closed=True),
}


def _domain(c):
    if c.closed:
        return 0.0, c.period
    lo, hi = c.param_range
    return max(lo, -5.0), min(hi, 30.0)


@pytest.mark.parametrize("name", list(CURVES))
def test_derivatives_match_finite_differences(name: str) -> None:
    c = CURVES[name]
    lo, hi = _domain(c)
    h = 1e-5
    for lam in np.linspace(lo + 0.1, hi - 0.1, 23):
        d = c.derivs(lam, 5)
        dp, dm = c.derivs(lam + h, 5), c.derivs(lam - h, 5)
        for k in range(5):
            fd = (np.array(dp[k]) - np.array(dm[k])) / (2 * h)
            scale = 1.0 + np.max(np.abs(d[k + 1]))
            assert np.allclose(fd, d[k + 1], atol=1e-5 * scale), (k, lam)


def _brute(c, p, lo, hi):
    lams = np.linspace(lo, hi, 20001)
    pts = np.array([c.derivs(x, 0)[0] for x in lams])
    i = int(np.argmin(np.linalg.norm(pts - p, axis=1)))
    return lams[i], float(np.linalg.norm(pts[i] - p))


@pytest.mark.parametrize("name", list(CURVES))
def test_projection_is_the_closest_point_inside_the_tube(name: str) -> None:
    c = CURVES[name]
    lo, hi = _domain(c)
    rng = np.random.default_rng(3)
    for _ in range(12):
        lam = rng.uniform(lo + 0.5, hi - 0.5)
        d = c.derivs(lam, 1)
        _, n1, n2 = frame(d[1])
        p = np.array(d[0]) + rng.uniform(-0.8, 0.8) * np.array(n1) + rng.uniform(-0.8, 0.8) * np.array(n2)
        pr = project(c, tuple(p))
        assert pr.in_tube
        _, bdist = _brute(c, p, lo - 2.0, hi + 2.0) if not c.closed else _brute(c, p, lo, hi)
        assert pr.dist_m == pytest.approx(bdist, abs=1e-5)
        assert pr.dist_m <= bdist + 1e-12
        # stationarity: the offset is orthogonal to the tangent
        s0, s1 = c.derivs(pr.lam, 1)
        assert abs(np.dot(np.array(s0) - p, s1)) < 1e-9


def test_projection_unwraps_lambda_on_closed_curves_and_never_jumps_branch() -> None:
    c = CURVES["circle"]
    lam = None
    lams = []
    for k in range(400):  # three laps, 0.5 m outside the circle
        th = 0.4 + 3 * 2 * math.pi * k / 399
        p = (5.5 * math.cos(th), 5.5 * math.sin(th), -2.0)
        pr = project(c, p, lam)
        lam = pr.lam
        lams.append(lam)
    d = np.diff(lams)
    assert np.all(np.abs(d) < 0.5)  # continuous, no wrap-around jumps
    assert lams[-1] - lams[0] == pytest.approx(-3 * c.length_m, rel=1e-3)  # counter-clockwise ⇒ λ decreases


@pytest.mark.parametrize("bearing_deg", [0.0, 90.0, 180.0, 270.0, 359.0])
@pytest.mark.parametrize("clockwise", [True, False])
def test_a_circle_projects_its_start_at_lambda_zero_from_any_start_bearing(bearing_deg, clockwise) -> None:
    # A follower engaging at a closed circle's start (no warm start) must be at λ = 0, not a
    # lap before it: at 270° (atan2's −π/2 against θ₀ = 3π/2) it was λ = −L, and TFL flew a
    # 1-turn mission circle 1.6 turns until the mission cut it off 4 m from the end
    c = Circle(center_ned_m=(0.0, 3.0, -3.0), radius_m=3.0, clockwise=clockwise,
               start_angle_rad=math.radians(bearing_deg))
    start = c.derivs(0.0, 0)[0]
    for dx, dy in ((0.0, 0.0), (0.02, 0.01), (-0.02, -0.01)):
        lam = project(c, (start[0] + dx, start[1] + dy, start[2])).lam
        assert abs(lam) < 0.05, (dx, dy, lam)


def test_projection_reports_leaving_the_tube() -> None:
    c = CURVES["circle"]
    pr = project(c, (0.3, 0.2, -2.0))  # near the centre of curvature
    assert not pr.in_tube and "curvature" in pr.reason
    pr = project(c, (9.0, 0.0, -2.0), tube_radius_m=2.0)
    assert not pr.in_tube and "tube radius" in pr.reason
    line = CURVES["line"]
    assert project(line, (1.0, 2.0, -3.5)).in_tube


@pytest.mark.parametrize("name", ["paper", "spline_open", "spline_closed", "helix"])
def test_arc_length_matches_a_fine_polyline_and_inverts(name: str) -> None:
    c = CURVES[name]
    lo, hi = _domain(c)
    fine = np.linspace(lo, hi, 40001)
    fpts = np.array([c.derivs(x, 0)[0] for x in fine])
    poly_len = np.sum(np.linalg.norm(np.diff(fpts, axis=0), axis=1))
    assert c.arc_length(hi) - c.arc_length(lo) == pytest.approx(poly_len, rel=1e-6)
    for lam in np.linspace(lo, hi, 11):
        assert c.param_at_arc(c.arc_length(lam)) == pytest.approx(lam, abs=1e-8)


def test_paper_curve_arc_length_starts_at_x_zero_and_is_not_x() -> None:
    c = CURVES["paper"]
    assert c.arc_length(0.0) == pytest.approx(0.0, abs=1e-12)
    assert c.arc_length(10.0) > 10.0 * 1.02  # λ = x is not arc length (paper's η₁₂ ≠ speed)


@pytest.mark.parametrize("name", ["spline_open", "spline_closed"])
def test_spline_interpolates_waypoints_and_is_c5(name: str) -> None:
    c = CURVES[name]
    wps = np.array(c.waypoints_ned_m)
    knots = c._knots
    for k, w in zip(knots, wps):
        assert np.allclose(c.derivs(k, 0)[0], w, atol=1e-9)
    h = 1e-9
    inner = list(knots[1:-1]) + ([knots[-1]] if c.closed else [])
    for k in inner:
        left, right = c.derivs(k - h, 5), c.derivs(k + h if k != knots[-1] else h, 5)
        for order in range(6):
            scale = 1.0 + np.max(np.abs(left[order]))
            assert np.allclose(left[order], right[order], atol=1e-5 * scale), (k, order)


def test_cubic_is_not_enough_spline_degree_is_seven() -> None:
    from mission.paths.spline import DEGREE

    assert DEGREE >= 6  # C⁵ needs degree ≥ 6; σ⁽⁵⁾ enters ϖ⁗


def test_frame_is_right_handed_and_defined_at_inflection_points() -> None:
    c = CURVES["paper"]
    for lam in np.linspace(-5, 30, 50):  # includes the quartic's inflection points
        t, n1, n2 = (np.array(v) for v in frame(c.derivs(lam, 1)[1]))
        assert np.allclose(np.cross(t, n1), n2) and abs(n1[2]) == 0.0
        assert np.allclose([t @ t, n1 @ n1, n2 @ n2, t @ n1, t @ n2, n1 @ n2], [1, 1, 1, 0, 0, 0])


def test_vertical_paths_are_refused() -> None:
    from mission.paths import PathError

    with pytest.raises(PathError, match="vertical"):
        Line(origin_ned_m=(0, 0, 0), direction_ned=(0, 0, -1))


def test_piecewise_profile_is_the_paper_speed_profile() -> None:
    prof = PiecewiseProfile(breaks_s=(20.0, 40.0), values=(1.0, 0.0, -1.0))
    assert [prof.at(t) for t in (0.0, 19.99, 20.0, 39.9, 40.0, 100.0)] == [1, 1, 0, 0, -1, -1]
    with pytest.raises(ValueError):
        PiecewiseProfile(breaks_s=(20.0,), values=(1.0,))


SPEC = {
    "kind": "path",
    "path": {"kind": "poly_graph", "coeffs": [0, -0.6, 0.11, -0.006, 1e-4], "z_m": -3},
    "motion": {"mode": "speed", "speed_m_s": [1, 0, -1], "breaks_s": [20, 40]},
    "yaw": {"mode": "sine", "amplitude_rad": 1.0, "wavenumber_rad_m": 1.0},
}


def test_path_reference_from_spec_builds_the_paper_reference() -> None:
    ref = path_reference_from_spec(SPEC)
    assert isinstance(ref.path, PolyGraph) and ref.path.z_m == -3.0
    assert ref.motion_at(10.0) == (MotionMode.SPEED, 1.0)
    assert ref.motion_at(45.0) == (MotionMode.SPEED, -1.0)
    assert ref.yaw.mode is YawMode.SINE and ref.yaw.profile(0.5)[0] == pytest.approx(math.sin(0.5))
    circ = path_reference_from_spec({"kind": "path", "path": {"kind": "circle", "center_ned_m": [0, 0, -2],
                                                              "radius_m": 3}, "motion": {"mode": "point",
                                                                                         "target_s_m": 2.0}})
    assert circ.path.closed and circ.motion_at(3.0) == (MotionMode.POINT, 2.0)


@pytest.mark.parametrize("patch, key", [
    ({"path": {"kind": "blob"}}, "reference.path.kind"),
    ({"path": {"kind": "circle", "center_ned_m": [0, 0, -2], "radius_m": -1}}, "reference.path"),
    ({"path": {"kind": "circle", "center_ned_m": [0, 0], "radius_m": 1}}, "reference.path.center_ned_m"),
    ({"path": {"kind": "line", "origin_ned_m": [0, 0, 0], "direction_ned": [0, 0, 1]}}, "reference.path"),
    ({"motion": {"mode": "speed", "speed_m_s": [1, 0], "breaks_s": [20, 40]}}, "reference.motion"),
    ({"motion": {"mode": "warp"}}, "reference.motion.mode"),
    ({"yaw": {"mode": "sine", "amplitude": 1}}, "reference.yaw.amplitude"),
    ({"colour": "red"}, "reference.colour"),
    ({"path": {"kind": "spline", "waypoints_ned_m": [[0, 0, -1]]}}, "reference.path"),
])
def test_bad_specs_raise_schema_errors_naming_the_key(patch: dict, key: str) -> None:
    with pytest.raises(SchemaError) as exc:
        path_reference_from_spec({**SPEC, **patch})
    assert exc.value.key_path == key
