"""Envelope generators: every family builds as a scenario reference and stays in its bounds."""

from __future__ import annotations

import math

import numpy as np
import pytest

from mission.paths import path_reference_from_spec
from mission.trajectory_specs import trajectory_from_spec
from quadsitl.campaign.generators import (
    G_M_S2,
    MIN_PATH_HEIGHT_M,
    PATH_FAMILIES,
    TRAJECTORY_FAMILIES,
    _lowest_height_m,
    _min_radius_m,
    generate,
)


def _max_speed_and_tilt(traj, t0: float, t1: float) -> tuple[float, float]:
    v_max = tilt_max = 0.0
    for t in np.arange(t0, t1, 0.01):
        r = traj.sample(float(t))
        v_max = max(v_max, math.hypot(*r.vel_ned_m_s))
        a = r.acc_ned_m_s2
        # tilt needed for the horizontal acceleration against gravity and the vertical one
        tilt_max = max(tilt_max, math.atan2(math.hypot(a[0], a[1]), G_M_S2 - a[2]))
    return v_max, math.degrees(tilt_max)


@pytest.mark.parametrize("family", TRAJECTORY_FAMILIES)
@pytest.mark.parametrize("takeoff", [0.0, 1.0])
def test_trajectory_families_build_and_respect_speed_and_tilt(family: str, takeoff: float) -> None:
    for seed in range(4):
        g = generate("trajectory", {"families": [family], "takeoff": takeoff}, np.random.default_rng(seed), "r")
        assert g.recorded["family"] == family and g.recorded["takeoff"] is bool(takeoff)
        traj = trajectory_from_spec(g.value)  # a sequence's joins are checked C⁴ here
        start = g.extra["start"]["pos_ned_m"]
        first = traj.sample(0.0).pos_ned_m
        if takeoff:
            assert start[2] == 0.0 and g.value["kind"] == "sequence"
        assert math.dist(start, first) < 1e-9  # the vehicle starts where the reference does
        if family == "step":
            assert g.recorded["step_m"] <= 5.0 + 1e-9
            continue
        v, tilt = _max_speed_and_tilt(traj, 0.0, 25.0)
        # the climb of a take-off and a helix's climb add a little to the sampled speed
        assert v <= 4.0 * 1.05 + 1.0, (family, seed, v)
        if family != "velocity_step":  # a velocity step asks for an infinite acceleration at its entry
            assert tilt <= 30.0 * 1.05, (family, seed, tilt)


def test_velocity_steps_start_at_full_speed_from_a_hover() -> None:
    for seed in range(6):
        g = generate("trajectory", {"families": ["velocity_step"], "takeoff": 0.0}, np.random.default_rng(seed), "r")
        traj = trajectory_from_spec(g.value)
        delay = g.value["delay_s"]
        assert math.hypot(*traj.sample(0.5 * delay).vel_ned_m_s) == 0.0
        assert math.hypot(*traj.sample(delay + 1e-6).vel_ned_m_s) == pytest.approx(g.recorded["speed_m_s"], rel=0.02)


def test_waypoint_sequences_have_3_to_10_points_within_20_m() -> None:
    for seed in range(10):
        g = generate("trajectory", {"families": ["waypoints"], "takeoff": 0.0}, np.random.default_rng(seed), "r")
        pts = g.value["points_ned_m"]
        assert 3 <= len(pts) <= 10
        assert max(abs(p[i]) for p in pts for i in (0, 1)) <= 10.0


@pytest.mark.parametrize("family", PATH_FAMILIES)
def test_path_families_build_and_respect_speed_radius_and_ends(family: str) -> None:
    for seed in range(3):
        g = generate("path", {"families": [family]}, np.random.default_rng(seed), "r")
        ref = path_reference_from_spec(g.value)
        speeds = g.value["motion"]["speed_m_s"]
        assert max(abs(v) for v in speeds) <= 2.0
        curve = ref.path
        if family != "helix":
            assert _min_radius_m(curve) >= 1.0 * 0.99
        if family.startswith("spline"):  # the others are flat, or climb from their altitude
            assert _lowest_height_m(curve) >= MIN_PATH_HEIGHT_M
        start = g.extra["start"]["pos_ned_m"]
        p0 = curve.derivs(0.0, 0)[0]
        assert math.dist(start[:2], p0[:2]) <= 2.0 + 1e-9  # up to 2 m off the path
        assert start[2] <= 0.0
        if not curve.closed and family != "helix":  # an open path is stopped before its ends
            s, t, breaks = 0.0, 0.0, [*g.value["motion"]["breaks_s"], 30.0]
            for v, b in zip(speeds, breaks):
                s += v * (b - t)
                t = b
                assert -1e-9 <= s <= curve.length_m


def test_path_profiles_include_stops_and_reversals() -> None:
    recs = [generate("path", {"families": ["circle"], "stop": 1.0, "reverse": 1.0}, np.random.default_rng(s), "r").recorded
            for s in range(3)]
    assert all(r["stops"] >= 1 and r["reversals"] >= 1 for r in recs)


def test_generators_repeat_for_a_seed() -> None:
    a = generate("path", {}, np.random.default_rng(5), "r")
    b = generate("path", {}, np.random.default_rng(5), "r")
    assert a == b
