"""TFL's and the paths' compiled kernels against their Python kernels, on many states.

Each kernel runs twice on the same inputs: as plain Python (the reference, what
``QUADSITL_JIT=0`` flies) and compiled by numba. The states are seeded random ones around
every curve kind plus the corners: on the curve, at λ = 0, at the knots and the seam of a
closed spline, past the ends of an open one, zero rates, past the singular tilt (a
bail-out), no drag / no disturbance, a singular D. The bound is bit for bit: the arithmetic
is the same, in the same order, without fast-math, and numba calls the same libm for
cos/sin/atan2/pow as CPython (measured: 0 ulp on every state here). The Python kernels
themselves equal the curve classes to the bit (checked here), and fly the former controller's
flights to the bit (the TFL scenario metrics, before and after).
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from firmware_sim.rotations import quat_from_euler, quat_to_dcm
from mission.paths import Circle, Helix, Line, PolyGraph, WaypointSpline, YawCommand, YawMode, kernel as pk, project
from quadsitl import kernels as qk
from quadsitl.control.model import RotorModel, VehicleModel
from quadsitl.control.tfl import kernels as tk, make
from quadsitl.control.tfl.outputs import yaw_code

# Measured on these states: every compiled result equals the Python one to the bit.
ULP_BOUND = 0

CURVES = {
    "line": Line(origin_ned_m=(1.0, 2.0, -3.0), direction_ned=(1.0, 0.5, 0.1)),
    "circle": Circle(center_ned_m=(1.0, 2.0, -3.0), radius_m=4.0),
    "helix": Helix(center_ned_m=(0.0, 0.0, -3.0), radius_m=3.0, climb_per_turn_m=2.0, clockwise=False,
                   start_angle_rad=0.4),
    "paper": PolyGraph(coeffs=(0.0, -0.6, 0.11, -0.006, 1e-4), z_m=-3.0, x_range_m=(-20.0, 50.0)),
    "closed spline": WaypointSpline(waypoints_ned_m=((0, 0, -2), (6, 1, -2.5), (8, 7, -3), (1, 8, -2)), closed=True),
    "open spline": WaypointSpline(waypoints_ned_m=((0, 0, -1), (8, 2, -4), (14, 10, -5), (10, 18, -6)), closed=False),
}
J = ((0.029, 0.0005, -0.0002), (0.0005, 0.031, 0.0003), (-0.0002, 0.0003, 0.055))
JINV = tuple(map(tuple, np.linalg.inv(np.array(J))))


@pytest.fixture(scope="module")
def compiled():
    assert qk.jit_enabled()  # numba is a declared dependency: these compare two different engines
    ks = tk.kernels()
    assert ks.arena_step is not None and ks.newton is not pk.newton
    eye4 = tuple(tuple(1.0 if i == j else 0.0 for j in range(4)) for i in range(4))
    return None, qk.compiled(tk.solve4, eye4, (1.0, 2.0, 3.0, 4.0)), ks.newton, ks.arena_step


def _ulps(a: float, b: float) -> int:
    if a == b or (math.isnan(a) and math.isnan(b)):
        return 0
    ia = np.array(a, dtype=np.float64).view(np.int64).item()
    ib = np.array(b, dtype=np.float64).view(np.int64).item()
    if (ia < 0) != (ib < 0):  # across zero: count from zero on both sides
        return abs(ia & 0x7FFFFFFFFFFFFFFF) + abs(ib & 0x7FFFFFFFFFFFFFFF)
    return abs(ia - ib)


def _flat(x):
    if isinstance(x, (tuple, list)):
        for y in x:
            yield from _flat(y)
    else:
        yield float(x)


def _worst(a, b) -> int:
    fa, fb = list(_flat(a)), list(_flat(b))
    assert len(fa) == len(fb)
    return max((_ulps(x, y) for x, y in zip(fa, fb)), default=0)


def _params(curve, rng: random.Random, n: int) -> list[float]:
    """Random λ plus the corners: 0, the knots and midpoints (splines), the ends and beyond."""
    data = curve.kernel_data
    lams = [rng.uniform(-30.0, 60.0) for _ in range(n)] + [0.0, -0.0, 1e-12]
    if data[0] == pk.SPLINE:
        knots = data[3]
        lams += list(knots) + list(data[4]) + [knots[-1] + 1e-9, knots[0] - 1e-9, 3.0 * knots[-1]]
    lo, hi = curve.param_range
    lams += [x for x in (lo, hi, lo - 1.0, hi + 1.0) if math.isfinite(x)]
    return lams


def _table_arc_length(curve, lam: float) -> float:
    """S(λ) from the curve's arc-length table (``curves.ArcTable``), laps added."""
    if not hasattr(curve, "_table"):
        return lam  # unit speed
    x, laps = curve._wrap(lam) if isinstance(curve, WaypointSpline) else (lam, 0)
    return laps * curve.length_m + curve._table.s(x)


@pytest.mark.parametrize("name", list(CURVES))
def test_path_kernels_equal_the_classes_and_compile_to_the_same(name: str, compiled) -> None:
    curve = CURVES[name]
    rng = random.Random(hash(name) % 1000)
    k_derivs = qk.compiled(pk.derivs, curve.kernel_arrays, 0.5)
    k_arc = qk.compiled(pk.arc_length, curve.kernel_arrays, 0.5)
    for lam in _params(curve, rng, 300):
        ref = tuple(curve.derivs(lam, 5))
        assert pk.derivs(curve.kernel_data, lam) == ref  # the Python kernel is the class, bit for bit
        assert _worst(k_derivs(curve.kernel_arrays, lam), ref) <= ULP_BOUND
        if not (curve.closed or math.isinf(curve.param_range[0])) and not (
                curve.param_range[0] <= lam <= curve.param_range[1]):
            continue  # the arc-length table covers the domain only
        s = _table_arc_length(curve, lam)
        assert pk.arc_length(curve.kernel_data, lam) == s  # the Python kernel is the table, bit for bit
        assert curve.arc_length(lam) == s
        assert _ulps(k_arc(curve.kernel_arrays, lam), s) <= ULP_BOUND


@pytest.mark.parametrize("name", list(CURVES))
def test_projection_newton_compiled_equals_python(name: str, compiled) -> None:
    newton = compiled[2]
    curve = CURVES[name]
    rng = random.Random(7)
    worst = 0
    for lam in _params(curve, rng, 200):
        s = curve.derivs(lam, 0)[0]
        for off in ((0.0, 0.0, 0.0), tuple(rng.uniform(-1.5, 1.5) for _ in range(3)), (0.0, 0.0, -3.0)):
            p = (s[0] + off[0], s[1] + off[1], s[2] + off[2])
            guess = lam + rng.uniform(-0.5, 0.5)
            a = pk.newton(curve.kernel_data, p[0], p[1], p[2], guess, 12)
            b = newton(curve.kernel_arrays, p[0], p[1], p[2], guess, 12)
            assert a[3] == b[3]
            worst = max(worst, _worst(a[:3] + a[4:], b[:3] + b[4:]))
    assert worst <= ULP_BOUND
    assert pk.Installed.arrays and pk.Installed.newton is newton  # project() goes through the compiled one


def _states(rng: random.Random, n: int):
    """(curve name, yaw, drag, dist, p, v, R, w, T, Tdot) near each curve, corners included."""
    yaws = (YawCommand(mode=YawMode.SINE, amplitude_rad=0.7, wavenumber_rad_m=0.9, phase_rad=0.3),
            YawCommand(mode=YawMode.TANGENT, yaw_rad=0.2), YawCommand(mode=YawMode.FIXED, yaw_rad=-1.0))
    for name, curve in CURVES.items():
        for i in range(n):
            lam = rng.uniform(0.0, 12.0)
            s = curve.derivs(lam, 0)[0]
            corner = i < 4  # on the path, level, at rest; then random
            p = s if corner else tuple(x + rng.uniform(-1.0, 1.0) for x in s)
            eul = (0.0, 0.0, 0.0) if corner else (rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6), rng.uniform(-3, 3))
            v = (0.0, 0.0, 0.0) if corner else tuple(rng.uniform(-4, 4) for _ in range(3))
            w = (0.0, 0.0, 0.0) if corner else tuple(rng.uniform(-3, 3) for _ in range(3))
            drag = None if i % 2 else (0.37, 0.42, 0.07)
            dist = None if i % 3 == 0 else tuple(rng.uniform(-3, 3) for _ in range(3))
            yield (name, yaws[i % 3], drag, dist, p, v, quat_to_dcm(quat_from_euler(*eul)), w,
                   rng.uniform(3.0, 30.0), 0.0 if corner else rng.uniform(-20, 20))


def test_solve4_compiled_equals_python(compiled) -> None:
    solve4 = compiled[1]
    rng = random.Random(5)
    mats = [tuple(tuple(rng.uniform(-5, 5) for _ in range(4)) for _ in range(4)) for _ in range(500)]
    mats += [((1.0, 0, 0, 0), (0, 1.0, 0, 0), (0, 0, 1.0, 0), (0, 0, 0, 1.0)),  # identity
             ((0.0, 1.0, 0, 0), (1.0, 0.0, 0, 0), (0, 0, 0, 2.0), (0, 0, 3.0, 0)),  # needs pivoting
             ((1.0, 2.0, 3.0, 4.0), (2.0, 4.0, 6.0, 8.0), (0, 0, 1.0, 0), (0, 0, 0, 1.0)),  # singular
             ((0.0,) * 4,) * 4]  # zero
    for A in mats:
        A = tuple(tuple(float(x) for x in row) for row in A)
        b = tuple(rng.uniform(-10, 10) for _ in range(4))
        ok_py, x_py = tk.solve4(A, b)
        ok_c, x_c = solve4(A, b)
        assert ok_py == ok_c
        assert _worst(x_py, x_c) == 0  # no libm in it: the same bits
    assert not tk.solve4(mats[-2], (1.0, 1.0, 1.0, 1.0))[0]


def _iris_like() -> VehicleModel:
    rotors = tuple(RotorModel(pos_frd_m=(0.18 * math.cos(a), 0.18 * math.sin(a), 0.0), yaw_torque_sign=sg,
                              torque_per_thrust_m=0.016, min_thrust_n=0.0, max_thrust_n=7.0, time_constant_s=0.03)
                   for a, sg in ((0.25 * math.pi, 1), (0.75 * math.pi, -1), (1.25 * math.pi, 1), (1.75 * math.pi, -1)))
    return VehicleModel(mass_kg=1.5, inertia_kg_m2=J, gravity_m_s2=9.81, rotors=rotors, max_tilt_rad=0.6,
                        linear_drag_frd_n_s_m=(0.555, 0.555, 0.1))


def _arena(curve, C, G, st, yaw_mode: int, yaw_par) -> tuple[np.ndarray, np.ndarray]:
    """``arena_step``'s array for these constants, state, curve and yaw, and its state's view."""
    A = np.zeros(tk.arena_size(len(C), curve.kernel_arrays))
    A[tk.A_NC] = len(C)
    g, s, _ = tk.arena_layout(len(C))
    A[tk.A_HEAD:g], A[g:s], A[s:s + tk.STATE_LEN] = C, np.ravel(G), st
    A[tk.A_YAW], A[tk.A_YAW + 1:tk.A_YAW + 5] = yaw_mode, yaw_par
    tk.arena_load_path(A, curve.kernel_arrays, curve.unit_speed, curve.closed, *curve.param_range)
    return A, A[s:s + tk.STATE_LEN]


@pytest.mark.parametrize("profile", [{}, {"motion_filter_rad_s": 0.0, "entry_filter_rad_s": 0.0,
                                          "disturbance_observer_rad_s": 0.0, "drag_model": False,
                                          "rotor_lag_compensation": False, "transverse_poles": (-4.0, -4.5, -5.0, -5.5)}])
def test_tfl_step_compiled_equals_python(profile, compiled) -> None:
    """The whole step (``tfl_step``, compiled as the controller flies it: ``arena_step``; the
    warm projection and guards, or the controller's
    projection; then ``laws``: the outputs, jets and D, (17)–(20), the solve, rotor scaling,
    integrators, prefilters, observer) on ≈ 1200 states, each mode, fresh and running state,
    rotor saturation included (7 N rotors), with the C and G of a real controller."""
    step = compiled[3]
    ctrl = make(_iris_like(), profile, 0.002)
    C, G = [float(x) for x in ctrl._C], [[float(x) for x in row] for row in ctrl._G]
    Ca, Ga = np.array(C), np.array(G)
    rng = random.Random(13)
    worst, n, codes = 0, 0, set()
    st = [0.0] * tk.STATE_LEN
    st[tk.Z1] = 14.7
    for i, (name, yaw, _, _, p, v, _, w, T, Td) in enumerate(_states(rng, 200)):
        roll = 1.4 if i % 25 == 0 else rng.uniform(-0.6, 0.6)  # 1.4 rad: past the singular tilt, a bail-out
        q = quat_from_euler(roll, rng.uniform(-0.6, 0.6), rng.uniform(-3.0, 3.0))
        curve = CURVES[name]
        pr = project(curve, p, None)
        if not pr.in_tube:
            continue
        first = rng.choice((0, 1, 2))
        fresh = rng.random() < 0.3
        if not fresh:  # a running state: integrators, references, observer, within their ranges
            st = [rng.uniform(-0.5, 0.5) for _ in range(tk.STATE_LEN)]
            st[tk.XREF_OK], st[tk.VHAT_OK] = 1.0, 1.0
        st[tk.Z1], st[tk.Z2] = T, Td
        mode, par = yaw_code(yaw)
        warm = rng.random() < 0.5
        lo, hi = curve.param_range
        guess = pr.lam + rng.uniform(-0.3, 0.3) if warm else pr.lam
        args = (curve.unit_speed, curve.closed, lo, hi, guess, pr.g_lam, pr.dist_m, rng.random() < 0.1, warm,
                p, v, q, w, mode, par, first, rng.uniform(-2, 2), fresh, 0.002)
        st_py = list(st)
        a = tk.tfl_step(curve.kernel_data, *args, C, G, st_py)
        A, st_c = _arena(curve, Ca, Ga, st, mode, par)
        b = step(A, *args[4:13], *args[15:])  # less what the arena holds
        worst = max(worst, _worst(a, b), _worst(st_py, [float(x) for x in st_c]))
        codes.add(int(a[0]))
        n += 1
    assert n > 1000
    assert worst <= ULP_BOUND
    assert {tk.OK, tk.SATURATED_ROTORS, tk.BAIL} <= codes  # both rotor-scaling branches, and bail-outs
