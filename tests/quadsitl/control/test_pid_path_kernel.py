"""The PID path follower's compiled kernels fly the same bits as their Python reference
(``control.pid_path``: ``follow`` and ``warm_follow``).

Seeded random vehicle states around every curve kind (on the path, off it, past the fade
distance, past an open curve's ends), every motion and yaw mode, step both forms from the
same state: every output must be equal (``==``). Then whole PID path flights: the compiled
tracker and the Python one give the same wrench at every control step.
"""

from __future__ import annotations

import dataclasses
import math
import random
from pathlib import Path

import pytest

from mission.flat_reference import FlatReference
from mission.paths import Circle, Helix, Line, PolyGraph, WaypointSpline, YawCommand, YawMode
from mission.paths.path_reference import MotionCommand, MotionMode, PathReference, PiecewiseProfile
from quadsitl import kernels as qk
from quadsitl.control import pid_path as pp
from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[3]

CURVES = {
    "line": Line(origin_ned_m=(1.0, -2.0, -3.0), direction_ned=(0.8, 0.5, -0.1)),
    "circle": Circle(center_ned_m=(2.0, 1.0, -2.0), radius_m=3.5, clockwise=False, start_angle_rad=0.3),
    "helix": Helix(center_ned_m=(0.0, 0.0, -3.0), radius_m=3.0, climb_per_turn_m=2.0),
    "paper": PolyGraph(coeffs=(0.0, -0.6, 0.11, -0.006, 1e-4), z_m=-3.0, x_range_m=(-10.0, 30.0)),
    "closed spline": WaypointSpline(waypoints_ned_m=((0, 0, -2), (6, 1, -2.5), (8, 7, -3), (1, 8, -2)), closed=True),
    "open spline": WaypointSpline(waypoints_ned_m=((0, 0, -1), (8, 2, -4), (14, 10, -5)), closed=False),
}


@pytest.fixture(scope="module")
def kernels():
    assert qk.jit_enabled()  # numba is a declared dependency: these compare two different engines
    follow_c, warm_c = pp.kernels()
    assert follow_c is not pp.follow and warm_c is not pp.warm_follow
    return follow_c, warm_c


def _lams(curve, rng: random.Random, n: int) -> list[float]:
    lo, hi = curve.param_range
    lo_f, hi_f = (lo, hi) if math.isfinite(lo) else (-20.0, 40.0)
    lams = [rng.uniform(lo_f - 2.0, hi_f + 2.0) for _ in range(n)] + [0.0]
    return lams + [x for x in (lo, hi) if math.isfinite(x)]


@pytest.mark.parametrize("name", list(CURVES))
def test_compiled_follow_equals_the_python_follow(name: str, kernels) -> None:
    follow_c, warm_c = kernels
    curve = CURVES[name]
    arrays, data = curve.kernel_arrays, curve.kernel_data
    lo, hi = (float(x) for x in curve.param_range)
    rng = random.Random(sum(map(ord, name)))
    n_warm_ok = 0
    for lam in _lams(curve, rng, 150):
        s = curve.derivs(lam, 0)[0]
        off = rng.choice((0.0, 0.3, 1.0, 3.0))  # on the path, within and past the fade
        p = tuple(c + rng.uniform(-off, off) for c in s)
        guess = lam + rng.uniform(-0.5, 0.5)
        t_prev = rng.randrange(0, 10**7)
        args = (t_prev + rng.choice((1000, 2000, 4000)), t_prev, rng.random() < 0.9,
                rng.choice((pp.SPEED, pp.POINT, pp.ACCEL)), rng.uniform(-3.0, 3.0) if rng.random() < 0.5 else
                rng.uniform(-5.0, 60.0), rng.uniform(-2.0, 2.0), rng.random() < 0.5,
                *(rng.uniform(-3.0, 3.0) for _ in range(3)), 0.95, 5.0, 3.0, 0.5, 2.0,
                rng.choice((pp.YAW_FIXED, pp.YAW_SINE, pp.YAW_TANGENT)), rng.uniform(-3.0, 3.0),
                rng.uniform(0.0, 1.0), rng.uniform(0.1, 2.0), rng.uniform(-3.0, 3.0))
        closed = bool(curve.closed)
        a = warm_c(arrays, closed, lo, hi, *p, guess, *args)
        b = pp.warm_follow(data, closed, lo, hi, *p, guess, *args)
        assert a == b
        n_warm_ok += a[0]
        dist = math.dist(p, s)
        assert follow_c(arrays, closed, lo, hi, lam, dist, *args) == pp.follow(data, closed, lo, hi, lam, dist, *args)
    assert n_warm_ok > 100  # most warm starts converge: the follow part ran through both forms


def _ref(curve, mode: MotionMode, value: float, yaw: YawCommand) -> PathReference:
    if mode is MotionMode.POINT:
        motion = MotionCommand(mode=mode, target_s_m=value)
    elif mode is MotionMode.SPEED:
        motion = MotionCommand(mode=mode, speed=PiecewiseProfile(breaks_s=(1.0,), values=(value, -value)))
    else:
        motion = MotionCommand(mode=mode, accel=PiecewiseProfile(breaks_s=(0.5,), values=(value, -value)))
    return PathReference(path=curve, motion=motion, yaw=yaw)


def test_the_tracker_with_compiled_kernels_equals_the_python_tracker(monkeypatch) -> None:
    # Given two trackers, one on the Python kernels (QUADSITL_JIT=0), one compiled
    monkeypatch.setenv("QUADSITL_JIT", "0")
    py = pp.PathTracker(k_point=0.95, v_max=5.0, brake_acc_m_s2=3.0)
    assert py._follow is pp.follow
    monkeypatch.setenv("QUADSITL_JIT", "1")
    jit = pp.PathTracker(k_point=0.95, v_max=5.0, brake_acc_m_s2=3.0)
    assert jit._follow is not pp.follow
    rng = random.Random(3)
    # When both follow the same wandering vehicle over every curve in turn (a new curve,
    # a new motion and yaw every 0.4 s; jumps that make the warm start fail now and then)
    pos, vel = [0.0, 0.0, -2.0], [0.0, 0.0, 0.0]
    t_us = 0
    yaws = (YawCommand(), YawCommand(mode=YawMode.SINE, amplitude_rad=0.5, wavenumber_rad_m=0.7),
            YawCommand(mode=YawMode.TANGENT, yaw_rad=0.2))
    n = 0
    for _ in range(3):
        for curve in CURVES.values():
            ref = _ref(curve, rng.choice(list(MotionMode)), rng.uniform(0.5, 3.0), rng.choice(yaws))
            for _ in range(200):
                t_us += 2000
                if rng.random() < 0.01:
                    pos = [c + rng.uniform(-4.0, 4.0) for c in pos]
                vel = [v + rng.gauss(0.0, 0.05) for v in vel]
                pos = [p + 0.002 * v for p, v in zip(pos, vel)]
                a = py.flat_floats(t_us, tuple(pos), tuple(vel), ref)
                b = jit.flat_floats(t_us, tuple(pos), tuple(vel), ref)
                # Then every reference and the state they carry are the same bits
                assert a == b
                assert (py._lam, py._v_cmd, py._t_prev) == (jit._lam, jit._v_cmd, jit._t_prev)
                n += 1
            # the vehicle drifts toward the reference, so the path is flown too
            pos = [p + 0.5 * (r - p) for p, r in zip(pos, a[:3])]
    assert n == 3 * len(CURVES) * 200
    # and the message built from the floats carries them (what ``flat`` returns)
    assert pp.flat_reference(a) == FlatReference(pos_ned_m=a[:3], vel_ned_m_s=a[3:6], acc_ned_m_s2=a[6:9],
                                                 yaw_rad=a[9], yaw_rate_rad_s=a[10])


@pytest.mark.parametrize("scenario", ["tfl-circle.yaml", "tfl-spline.yaml", "tfl-paper.yaml"])
def test_pid_path_flights_are_the_same_bits_with_the_python_tracker(scenario: str) -> None:
    # Given the PID flying an example path flight twice: the tracker compiled, then Python
    wrenches = []
    for python_tracker in (False, True):
        sc = dataclasses.replace(load_scenario(ROOT / "mission/examples" / scenario), duration_s=6.0)
        flight = build_flight(sc, controller="pid")
        ctrl = flight.es.stack.controllers[flight.controller]
        tracker = ctrl._path
        assert (tracker._follow is pp.follow) is False
        if python_tracker:
            tracker._follow, tracker._warm_follow = pp.follow, pp.warm_follow
        out: list[tuple[float, ...]] = []
        step = ctrl.step_wrench

        def logged(*a, step=step, out=out):
            w = step(*a)
            out.append(w)
            return w

        ctrl.step_wrench = logged
        fly(flight)
        wrenches.append(out)
    # Then every control step's wrench is the same, bit for bit
    assert len(wrenches[0]) > 2500 and wrenches[0] == wrenches[1]
