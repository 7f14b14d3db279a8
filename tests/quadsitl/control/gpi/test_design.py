"""Pole placement, Hurwitz check and the discrete closed loop of the GPI controller."""

from __future__ import annotations

import math
import sys
from pathlib import Path

import numpy as np
import pytest

from firmware_sim.rotations import quat_from_rotvec, quat_mul
from mission.flat_reference import FlatReference
from qsconfig import SchemaError
from quadsitl.control.allocation import Allocator
from quadsitl.control.gpi import make

sys.path.insert(0, str(Path(__file__).parents[1]))
from plant import IRIS, NO_LAG_S, Plant, model_of, scaled

DT = 0.002
MODEL = model_of(IRIS)
# The simulator flying exactly the controller's model: no rotor lag, no drag
IDEAL = scaled(IRIS, time_constant_s=NO_LAG_S, drag="none")
IDEAL_MODEL = model_of(IDEAL)
POLES_XY_BAD_INJ = [[-1.0, 0.0]] * 7  # seven poles for the 5th-order injected loop


@pytest.mark.parametrize(
    ("profile", "key", "words"),
    [
        ({"x": {"poles": [[-1, 0], [-2, 0], [-3, 0], [0.5, 0], [-1, 1], [-1, -1], [-2, 0]]}}, "controller_profile.x", "not Hurwitz"),
        ({"z": {"coefficients": [1, 1, 1, 1, 1, 1, 1]}}, "controller_profile.z", "not Hurwitz"),
        ({"yaw": {"poles": [[-1, 0], [0.0, 2.0], [0.0, -2.0]]}}, "controller_profile.yaw", "not Hurwitz"),
        ({"y": {"poles": [[-1, 1], [-2, 0], [-3, 0], [-4, 0], [-5, 0], [-6, 0], [-7, 0]]}}, "controller_profile.y.poles", "conjugate"),
        ({"x": {"poles": [[-1, 0]]}}, "controller_profile.x.poles", "needs 7"),
        ({"x": {"omega_rad_s": -2.0}}, "controller_profile.x", "> 0"),
        ({"discretisation": "zoh", "x": {"omega_rad_s": 10.0}}, "controller_profile.x", "too fast"),
        ({"x": {"omega_rad_s": 2.0, "poles": [[-1, 0]] * 7}}, "controller_profile.x", "exactly one"),
        ({"gain": 3}, "controller_profile.gain", "unknown key"),
        ({"discretisation": "tustin", "x": {"omega_rad_s": 3.0, "rolloff": 1}}, "controller_profile.x.rolloff", "pole_matched"),
        ({"x": {"omega_rad_s": 3.0, "rolloff": 5}}, "controller_profile.x", "rolloff"),
        ({"x": {"omega_rad_s": 3.0, "real_scale": 0.0}}, "controller_profile.x", "real_scale"),
        ({"derivatives": "estimated", "position_feedback": "filtered", "x": {"poles": POLES_XY_BAD_INJ}}, "controller_profile.x.poles", "needs 5"),
        ({"derivatives": "estimated", "position_feedback": "filtered", "x": {"omega_rad_s": 3.0, "rolloff": 1}}, "controller_profile.x.rolloff", "reconstructed"),
        ({"derivatives": "estimated"}, "controller_profile", "filtered"),
        ({"x": {"omega_rad_s": 6.0, "inner_rad_s": 9.0}}, "controller_profile.x.inner_rad_s", "estimated"),
        ({"preset": "gps", "x": {"omega_rad_s": None, "poles": POLES_XY_BAD_INJ[:5]}}, "controller_profile.x", "needs omega_rad_s"),
    ],
)
def test_bad_pole_choices_are_refused_with_the_key(profile, key, words):
    with pytest.raises(SchemaError) as exc:
        make(MODEL, profile, DT)
    assert exc.value.key_path == key
    assert words in exc.value.reason


def test_gains_are_the_characteristic_coefficients():
    ctrl = make(MODEL, {"x": {"omega_rad_s": 2.0, "zeta": 0.7}, "yaw": {"omega_rad_s": 3.0, "zeta": 1.0}}, DT)
    want = np.polymul(np.polymul(np.polymul([1, 2.8, 4], [1, 2.8, 4]), [1, 2.8, 4]), [1, 2])
    np.testing.assert_allclose(ctrl.bank.comps[0].k, want[1:])
    np.testing.assert_allclose(ctrl.bank.comps[3].k, np.polymul([1, 6, 9], [1, 3])[1:])


# ---------------------------------------------------------------- linearised closed loop

POLES_XY = [[-2.0, 0.0], [-2.6, 0.0], [-3.3, 0.0], [-1.6, 1.1], [-1.6, -1.1], [-2.4, 2.0], [-2.4, -2.0]]
POLES_Z = [[-3.0, 0.0], [-3.8, 0.0], [-4.6, 0.0], [-2.2, 1.5], [-2.2, -1.5], [-3.2, 2.6], [-3.2, -2.6]]
POLES_YAW = [[-3.0, 0.0], [-2.2, 1.8], [-2.2, -1.8]]
# The motor-lag leads are off: the plant (IDEAL) has no rotor lag to invert, and the designed
# poles are those of the loop without actuator dynamics. The one-period map has one fix
# instant, so the fix schedule is off (it would fly the gps side until fixes prove fast).
PROFILE = {"x": {"poles": POLES_XY}, "y": {"poles": POLES_XY}, "z": {"poles": POLES_Z},
           "yaw": {"poles": POLES_YAW}, "rate_loop_rad_s": 40.0,
           "motor_lag_lead": False, "torque_lag_lead": False, "fix_schedule": False}


def _pack(plant, ctrl, q0):
    dq = quat_mul((q0[0], -q0[1], -q0[2], -q0[3]), plant.q)
    rv = [2.0 * math.copysign(1.0, dq[0]) * c for c in dq[1:]]
    return np.array([*plant.pos, *plant.vel, *rv, *plant.w, ctrl.u, ctrl.du, *(v for row in ctrl.bank.xc for v in row), *ctrl.w_ref])


def _unpack(x, plant, ctrl, q0):
    # the simulator started again in state x (its rotors have no lag: they hold no state)
    plant.reset(tuple(float(v) for v in x[0:3]), tuple(float(v) for v in x[3:6]),
                quat_mul(q0, quat_from_rotvec(tuple(float(v) for v in x[6:9]))),
                tuple(float(v) for v in x[9:12]), None)
    ctrl.u, ctrl.du = float(x[12]), float(x[13])
    k = 14
    for i, xc in enumerate(ctrl.bank.xc):
        ctrl.bank.xc[i] = [float(v) for v in x[k:k + len(xc)]]
        k += len(xc)
    ctrl.w_ref = [float(v) for v in x[k:k + 3]]


def _period_map(x, plant, ctrl, q0, ref):
    _unpack(x, plant, ctrl, q0)
    est = plant.estimate(0)
    out = ctrl.step(0, est, ref)
    cmd = Allocator(IDEAL_MODEL).allocate(out.wrench)
    plant.step(cmd)
    plant.step(cmd)
    return _pack(plant, ctrl, q0)


# derivatives: estimated (the gps preset's state injection): 5 poles per axis
POLES_XY_INJ = [[-2.0, 0.0], [-1.6, 1.1], [-1.6, -1.1], [-2.4, 2.0], [-2.4, -2.0]]
POLES_Z_INJ = [[-3.0, 0.0], [-2.2, 1.5], [-2.2, -1.5], [-3.2, 2.6], [-3.2, -2.6]]
# The plant (IDEAL) has no drag: neither has the model the injected states are built with.
PROFILE_INJ = {**PROFILE, "x": {"poles": POLES_XY_INJ}, "y": {"poles": POLES_XY_INJ}, "z": {"poles": POLES_Z_INJ},
               "derivatives": "estimated", "position_feedback": "filtered", "drag_ned_n_s_m": [0.0, 0.0, 0.0]}
# the gps preset's form: ω and ζ with a faster inner pair (AxisPoles.inner_rad_s)
INNER_XY, INNER_Z = {"omega_rad_s": 2.0, "zeta": 0.9, "inner_rad_s": 3.0}, {"omega_rad_s": 2.5, "zeta": 0.9, "inner_rad_s": 4.0}
PROFILE_INNER = {**PROFILE_INJ, "x": INNER_XY, "y": INNER_XY, "z": INNER_Z}
# ... and with the real (integral) pole moved out (AxisPoles.real_scale)
REAL_XY, REAL_Z = {**INNER_XY, "real_scale": 2.0}, {**INNER_Z, "real_scale": 1.6}
PROFILE_REAL = {**PROFILE_INJ, "x": REAL_XY, "y": REAL_XY, "z": REAL_Z}


def _inner_poles(axis):
    w, z, wi = axis["omega_rad_s"], axis["zeta"], axis["inner_rad_s"]
    pair = lambda v: [[-z * v, v * math.sqrt(1 - z * z)], [-z * v, -v * math.sqrt(1 - z * z)]]  # noqa: E731
    return pair(w) + [[-axis.get("real_scale", 1.0) * w, 0.0]] + pair(wi)


@pytest.mark.parametrize(("rolloff", "injected"), [(0, False), (1, False), (0, True), (0, "inner"), (0, "real")])
def test_linearised_discrete_closed_loop_has_the_designed_poles(rolloff, injected):
    # Given the controller's own model as the plant (no lag), hovering at ψ = 0.4 rad
    model = IDEAL_MODEL
    if injected:  # e, ė from the estimate, ë, e⃛ from the model, one integral per axis
        profile = {"inner": PROFILE_INNER, "real": PROFILE_REAL}.get(injected, PROFILE_INJ)
    else:
        profile = {k: (dict(v, rolloff=rolloff, rolloff_rad_s=30.0) if k in "xyz" else v) for k, v in PROFILE.items()}
    ctrl = make(model, profile, DT)
    q0 = quat_from_rotvec((0.0, 0.0, 0.4))
    plant = Plant(IDEAL, pos=(0.0, 0.0, -2.0), q=q0)
    ref = FlatReference(pos_ned_m=(0.0, 0.0, -2.0), yaw_rad=0.4)
    ctrl.engage(0, plant.estimate(0), model.weight_n)
    ctrl.step(0, plant.estimate(0), ref)  # the bumpless initialisation at the fixed point
    n = 12 + 2 + sum(len(xc) for xc in ctrl.bank.xc) + 3
    x0 = np.zeros(n)
    x0[2], x0[12] = -2.0, model.weight_n
    # When the one-period map is linearised about the hover
    f0 = _period_map(x0, plant, ctrl, q0, ref)
    np.testing.assert_allclose(f0, x0, atol=1e-9)  # it is a fixed point
    jac = np.zeros((n, n))
    for i in range(n):
        h = 1e-6 * max(1.0, abs(x0[i]))
        xp, xm = x0.copy(), x0.copy()
        xp[i] += h
        xm[i] -= h
        jac[:, i] = (_period_map(xp, plant, ctrl, q0, ref) - _period_map(xm, plant, ctrl, q0, ref)) / (2 * h)
    s_poles = np.log(np.linalg.eigvals(jac).astype(complex)) / DT
    # Then every designed pole (x, y, z: eq. 53; ψ: Fig. 2) is there within 1 %
    xy, z = (POLES_XY_INJ, POLES_Z_INJ) if injected else (POLES_XY, POLES_Z)
    if injected == "inner":
        xy, z = _inner_poles(INNER_XY), _inner_poles(INNER_Z)
    elif injected == "real":
        xy, z = _inner_poles(REAL_XY), _inner_poles(REAL_Z)
    designed = [complex(*p) for p in xy * 2 + z + POLES_YAW] + [complex(-30.0)] * (3 * rolloff)
    remaining = list(s_poles)
    for p in designed:
        k = int(np.argmin([abs(r - p) for r in remaining]))
        assert abs(remaining[k] - p) <= 0.01 * abs(p), (p, remaining[k])
        remaining.pop(k)
    # and the rest are the inner rate loop's, at its bandwidth, stable
    assert len(remaining) == 3
    for r in remaining:
        assert r.real < 0 and abs(r + 40.0) < 0.1 * 40.0, r


def test_tustin_moves_the_poles_and_pole_matching_does_not():
    """Why the default is pole-matched: the 7th-order loop is too sensitive for Tustin."""
    from quadsitl.control.gpi.config import AxisPoles, Discretisation
    from quadsitl.control.gpi.design import design_axis, sampled_closed_loop

    axis = AxisPoles(poles=tuple(tuple(p) for p in POLES_XY))
    want = np.sort_complex(np.array([complex(*p) for p in POLES_XY]))
    errs = {}
    for method in (Discretisation.POLE_MATCHED, Discretisation.TUSTIN):
        comp = design_axis(axis, 7, DT, method, "x")
        w = np.linalg.eigvals(sampled_closed_loop(comp, 4))
        got = np.sort_complex(np.log(1.0 + DT * w.astype(complex)) / DT)
        errs[method] = max(abs(g - p) / abs(p) for g, p in zip(got, want))
    assert errs[Discretisation.POLE_MATCHED] < 1e-6
    assert errs[Discretisation.TUSTIN] > 0.05


def test_rolloff_makes_the_compensator_strictly_proper_with_falling_gain():
    from quadsitl.control.gpi.config import AxisPoles, Discretisation
    from quadsitl.control.gpi.design import design_axis

    plain = design_axis(AxisPoles(omega_rad_s=8.0), 7, DT, Discretisation.POLE_MATCHED, "x")
    rolled = design_axis(AxisPoles(omega_rad_s=8.0, rolloff=1, rolloff_rad_s=40.0), 7, DT, Discretisation.POLE_MATCHED, "x")
    assert plain.d > 1e4 and rolled.d == 0.0
    assert len(rolled.b) == len(plain.b) + 1

    def gain(comp, w):
        a = np.array(comp.a)
        b = np.array(comp.b).reshape(-1, 1)
        c = np.array(comp.c).reshape(1, -1)
        delta = (np.exp(1j * w * DT) - 1.0) / DT
        return abs((c @ np.linalg.solve(delta * np.eye(len(a)) - a, b))[0, 0] + comp.d)

    assert gain(rolled, 500.0) < 0.2 * gain(plain, 500.0)


@pytest.mark.parametrize("profile", [{}, {"preset": "gps"}, {"x": {"omega_rad_s": 4.0, "rolloff": 2}}])
def test_generated_compensator_kernels_equal_the_row_loops_bit_for_bit(profile):
    # The per-step compensators run as generated straight-line code; the δ form written as
    # loops over the matrix rows (each sum from 0.0, left to right) must give the same bits.
    from quadsitl.control.gpi.compensators import compensator_kernels

    ctrl = make(MODEL, profile, DT)
    rng = np.random.default_rng(4)
    for c in ctrl.bank.comps:
        output, advance = compensator_kernels(c)
        for _ in range(50):
            x = [float(v) for v in rng.normal(size=len(c.b))]
            e = float(rng.normal())
            acc = 0.0
            for cj, xj in zip(c.c, x):
                acc += cj * xj
            assert output(x, e) == acc + c.d * e
            nxt = []
            for xi, row, bi in zip(x, c.a, c.b):
                acc = 0.0
                for aj, xj in zip(row, x):
                    acc += aj * xj
                nxt.append(xi + DT * (acc + bi * e))
            assert advance(x, e, DT) == nxt


# ---------------------------------------------------------------- saturation and fix schedule


@pytest.mark.parametrize("rate", [10.0, 20.0, 40.0])
def test_anti_windup_gain_places_the_saturated_dynamics(rate):
    from quadsitl.control.gpi.design import anti_windup_gain

    ctrl = make(MODEL, {"anti_windup_rad_s": rate}, DT)
    for comp in ctrl.bank.comps[:3]:
        gain = np.array(anti_windup_gain(comp, rate)).reshape(-1, 1)
        eig = np.linalg.eigvals(np.array(comp.a) - gain @ np.array(comp.c).reshape(1, -1))
        want = (math.exp(-rate * DT) - 1.0) / DT
        # a repeated root: numerically split by ~ε^(1/n) of its size
        assert np.all(np.abs(eig - want) < 0.02 * abs(want)), eig


def test_fix_schedule_flies_the_gps_side_until_the_fixes_are_fast():
    model = MODEL
    ctrl = make(model, {}, DT)
    assert ctrl.slow_fix is not None and ctrl.slow_fix.filtered
    assert make(model, {"preset": "gps"}, DT).slow_fix is None  # a preset is flown as given
    plant = Plant(IRIS, pos=(0.0, 0.0, -2.0))
    ref = FlatReference(pos_ned_m=(0.0, 0.0, -2.0), yaw_rad=0.0)
    ctrl.engage(0, plant.estimate(0), model.weight_n)
    sides = []
    for k in range(60):  # fixes every 10 ms (motion capture)
        t_us = k * 2000
        est = plant.estimate(t_us)
        est = type(est)(**{**{f: getattr(est, f) for f in est.__slots__}, "pos_meas_t_us": (t_us // 10000) * 10000})
        ctrl.step(t_us, est, ref)
        sides.append(ctrl._on_slow)
    assert sides[0] and not sides[-1]  # safe side first, the profile's own once 3 gaps ≤ 30 ms
    assert sides.index(False) == 15  # the fourth fix (t = 30 ms) is the third gap
