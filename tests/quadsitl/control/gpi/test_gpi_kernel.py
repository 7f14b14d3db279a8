"""GPI's compiled step (``gpi/kernel.py`` through ``gpi/engaged.py``) flies the same bits as
the readable controller.

- Example flights (and variants: a step, a figure eight, a helix in wind with a fix dropout
  and a weak rotor, a take-off into a gust, all on the mocap default; a GPS take-off on the
  ``gps`` preset) flown with ``QUADSITL_JIT=0`` (the Python step on every tick) and with the
  kernel: every command and every ``ControlOutput`` equal (``==``).
- Seeded random sequences of estimates and references (large errors, reference steps, fix
  dropouts, tilt and thrust limits, the ground): the reference controller against the
  compiled one, output by output; and the kernel's Python form against its compiled form,
  result and state, on the same ticks.
"""

from __future__ import annotations

import dataclasses
import math
import random
import sys
from pathlib import Path

import pytest

from firmware_sim.profile import load_vehicle_profile
from firmware_sim.rotations import quat_from_euler
from mission.flat_reference import FlatReference
from quadsitl.control import gpi
from quadsitl.control.gpi import engaged, kernel as K
from quadsitl.control.gpi.controller import GpiController
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.runtime.flight import fly
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile

sys.path.insert(0, str(Path(__file__).parents[1]))
from plant import example_flight

FIGURE8 = {"kind": "figure8", "center_ned_m": [0.0, 0.0, -2.0], "half_length_m": 2.0, "width_m": 1.0,
           "omega_rad_s": 0.8, "ramp_s": 1.0, "yaw": "heading"}
STEP = {"kind": "step", "start_ned_m": [2.0, 0.0, -2.0], "target_ned_m": [2.6, 0.3, -2.2], "t_step_s": 0.8}

WIND = {"steady_ned_m_s": [4.0, -2.5, 0.3], "dryden": {"intensity_m_s": 0.5, "length_scale_m": 100.0, "airspeed_m_s": 5.0}}
DROPOUT = [{"kind": "sensor_dropout", "sensor": "position", "start_s": 1.5, "end_s": 1.9},
           {"kind": "rotor_thrust_loss", "rotor_index": 1, "fraction": 0.1, "start_s": 2.2}]

# (scenario, keys changed, seconds flown): each exercises other branches of the step. The
# mocap flights fly the default profile (the fix schedule starts them on the gps preset's
# side); the GPS take-off flies the gps preset.
FLIGHTS = {
    "step": ("gpi-helix.yaml", {"reference": STEP}, 2.5),
    "figure-eight": ("gpi-helix.yaml", {"reference": FIGURE8}, 2.5),
    "helix-in-wind-dropout": ("gpi-helix.yaml", {"wind": WIND, "faults": DROPOUT}, 3.0),
    "gps-take-off": ("gpi-takeoff-helix-gps.yaml", {}, 4.0),
    "mocap-take-off-gust": ("gpi-helix-disturbed.yaml", {}, 3.5),
}


def _fly(monkeypatch, jit: bool, name: str) -> tuple[list, int]:
    monkeypatch.setenv("QUADSITL_JIT", "1" if jit else "0")
    flight = example_flight(*FLIGHTS[name])
    stack = flight.es.stack
    ctrl = stack.controllers[flight.controller]
    assert isinstance(ctrl, engaged.EngagedGpi) and (ctrl._kernel is not None) == jit
    seen: list = []
    kernel_ticks = [0]
    control = stack.control_thrusts  # what the flight loop calls per tick

    def record(t_us, setpoint):
        thrusts = control(t_us, setpoint)
        kernel_ticks[0] += ctrl._last[1] is engaged._KERNEL_FLEW
        seen.append((thrusts, stack.output))
        return thrusts

    stack.control_thrusts = record
    fly(flight)
    return seen, kernel_ticks[0]


@pytest.mark.parametrize("name", sorted(FLIGHTS))
def test_flights_with_the_kernel_equal_the_python_step(monkeypatch, name: str) -> None:
    python, none = _fly(monkeypatch, False, name)
    kernel, ticks = _fly(monkeypatch, True, name)
    assert none == 0 and ticks > len(kernel) // 3  # the kernel flew most engaged ticks
    assert len(python) == len(kernel)
    for i, (a, b) in enumerate(zip(python, kernel)):
        assert a == b, f"tick {i}"


# ---------------------------------------------------------------- seeded random states
def _model():
    return vehicle_model_from_profile(load_vehicle_profile("iris"))


def _controllers(monkeypatch, profile: dict) -> tuple[GpiController, engaged.EngagedGpi]:
    monkeypatch.setenv("QUADSITL_JIT", "1")
    fast = gpi.make(_model(), profile, 0.002)
    assert fast._kernel is not None
    with monkeypatch.context() as m:  # the readable controller alone, built as make builds it
        m.setattr(gpi, "EngagedGpi", GpiController)
        ref = gpi.make(_model(), profile, 0.002)
    assert type(ref) is GpiController
    return ref, fast


def _sequence(rng: random.Random, n: int, on_ground: bool):
    """(t, estimate, reference) ticks: a moving reference with steps, an estimate near it
    with jumps, fixes at 100 Hz with latency and dropouts, tilts up to the limits."""
    t_us, fix_t, fix_pos = 0, 0, (0.0, 0.0, 0.0)
    off = [rng.uniform(-0.05, 0.05) for _ in range(3)]
    step = [0.0, 0.0, 0.0]
    for k in range(n):
        t_us += 2000
        s = t_us * 1e-6
        if rng.random() < 0.01:
            step = [rng.uniform(-1.0, 1.0) for _ in range(3)]  # a position step in y*
        w = 0.6
        moving = not on_ground or k > 200
        amp = 1.5 if moving else 0.0
        pos = (amp * math.cos(w * s) + step[0], amp * math.sin(w * s) + step[1], (-2.0 if not on_ground else 0.0) + step[2] * moving)
        vel = (-amp * w * math.sin(w * s), amp * w * math.cos(w * s), 0.0)
        acc = (-amp * w * w * math.cos(w * s), -amp * w * w * math.sin(w * s), 0.0)
        jerk = (amp * w**3 * math.sin(w * s), -amp * w**3 * math.cos(w * s), 0.0)
        snap = (amp * w**4 * math.cos(w * s), amp * w**4 * math.sin(w * s), 0.0)
        ref = FlatReference(pos_ned_m=pos, vel_ned_m_s=vel, acc_ned_m_s2=acc, jerk_ned_m_s3=jerk, snap_ned_m_s4=snap,
                            yaw_rad=0.3 * s, yaw_rate_rad_s=0.3, yaw_acc_rad_s2=0.0)
        if rng.random() < 0.01:
            off = [rng.uniform(-1.5, 1.5) for _ in range(3)]  # far from the reference: re-anchors
        else:
            off = [0.99 * o + rng.gauss(0.0, 0.002) for o in off]
        true = tuple(pos[i] + off[i] for i in range(3))
        dropout = (k // 60) % 5 == 3  # 0.12 s without fixes, every 0.6 s: stale-fix fallback
        if t_us - fix_t >= 10_000 and not dropout:
            fix_t, fix_pos = t_us - 4000, true
        tilt = 1.2 if rng.random() < 0.02 else 0.15  # now and then beyond the tilt limit
        q = quat_from_euler(rng.uniform(-tilt, tilt), rng.uniform(-tilt, tilt), 0.3 * s + rng.uniform(-0.1, 0.1))
        est = StateEstimate(
            t_us=t_us - 1000, pos_ned_m=true, vel_ned_m_s=tuple(v + rng.gauss(0.0, 0.05) for v in vel),
            q_ned_frd=q, rate_frd_rad_s=tuple(rng.gauss(0.0, 0.3) for _ in range(3)), yaw_rad=0.3 * s,
            pos_meas_ned_m=fix_pos, pos_meas_t_us=fix_t, heading_meas_rad=0.3 * s + rng.gauss(0.0, 0.01),
            attitude_valid=True, position_valid=True)
        yield t_us, est, ref


PROFILES = {"default": {}, "gps": {"preset": "gps"}, "freeze": {"anti_windup": "freeze"},
            "lead": {"torque_lag_lead": True, "rate_loop_rad_s": 0.0},
            # the additions switched off, the fused position fed back
            "plain": {"position_feedback": "filtered", "reanchor_error_m": None, "jump_anchor": False,
                      "governor_max_rad_s": None, "anchor_acc_hz": None, "stale_fix_s": None,
                      "align_reference_to_fix": False, "motor_lag_lead": False, "anti_windup": "none",
                      "fix_schedule": False}}


# seed 2 engages on the ground (the spool-up, then the lift-off)
CASES = [("default", 0), ("default", 2), ("gps", 0), ("freeze", 1), ("lead", 1), ("plain", 1)]


@pytest.mark.parametrize(("profile", "seed"), CASES)
def test_random_ticks_compiled_equal_the_readable_controller(monkeypatch, profile: str, seed: int) -> None:
    ref, fast = _controllers(monkeypatch, PROFILES[profile])
    rng = random.Random(seed)
    on_ground = seed == 2
    first = True
    kernel_ticks = 0
    # the kernel's Python form against the compiled one, on every tick the kernel flies
    compiled = fast._kernel
    sides = [fast] + ([fast.slow_fix] if fast.slow_fix is not None else [])
    checked = [0]

    def both(*args):
        st = args[-1]
        st_py = st.copy()
        r_c = compiled(*args)
        r_py = K.gpi_step(*args[:-1], st_py)
        assert r_c == tuple(float(x) for x in r_py)
        assert st.tolist() == st_py.tolist()
        checked[0] += r_c[0] != K.BAIL
        return r_c

    for side in sides:
        side._kernel = both
    for t_us, est, r in _sequence(rng, 600, on_ground):
        if first:
            thrust = 0.0 if on_ground else rng.uniform(0.8, 1.2) * ref.weight
            ref.engage(t_us, est, thrust)
            fast.engage(t_us, est, thrust)
            first = False
        a = ref.step(t_us, est, r)
        if t_us % 194_000 == 0:  # now and then the reference's own entry, on the same controller
            b = fast.step(t_us, est, r)
        else:
            fast.step_wrench(t_us, est, r)
            b = fast.last_output()
        kernel_ticks += fast._last[1] is engaged._KERNEL_FLEW
        assert a == b
    assert kernel_ticks > (50 if on_ground else 200) and checked[0] == kernel_ticks
    assert ref.u == fast.u or fast._in_array  # (the objects are stale while the array holds the state)


def test_state_round_trips_through_the_array(monkeypatch) -> None:
    _, fast = _controllers(monkeypatch, {})
    rng = random.Random(5)
    seq = _sequence(rng, 400, False)
    t_us, est, r = next(seq)
    fast.engage(t_us, est, fast.weight)
    for t_us, est, r in seq:
        fast.step_wrench(t_us, est, r)
    side = fast.slow_fix if fast._on_slow else fast
    side._to_objects()
    st = side._st[:K.S_OUT].copy()  # (then the last step's logged signals)
    side._to_array()
    assert side._st[:K.S_OUT].tolist() == st.tolist()
    assert isinstance(side.u, float) and isinstance(side.bank.xc[0][0], float)


def test_python_step_flies_when_compiling_is_off(monkeypatch) -> None:
    monkeypatch.setenv("QUADSITL_JIT", "0")
    ctrl = gpi.make(_model(), {}, 0.002)
    assert ctrl._kernel is None and ctrl.slow_fix._kernel is None


def test_an_int_reference_converts_instead_of_compiling_in_flight(monkeypatch) -> None:
    # a reference written with ints must not make numba compile a second specialisation
    # mid-flight (seconds of stall): the kernel has one signature, the ints convert
    ref, fast = _controllers(monkeypatch, {"fix_schedule": False})
    seq = _sequence(random.Random(1), 50, False)
    t_us, est, _ = next(seq)
    ref.engage(t_us, est, ref.weight)
    fast.engage(t_us, est, fast.weight)
    for t_us, est, _ in seq:
        r = FlatReference(pos_ned_m=(1, 0, -2), vel_ned_m_s=(0, 1, 0), yaw_rad=0)
        assert ref.step(t_us, est, r) == (fast.step_wrench(t_us, est, r), fast.last_output())[1]
    assert len(fast._kernel.signatures) == 1


def test_non_finite_inputs_give_the_same_outputs(monkeypatch) -> None:
    # a NaN fix and an infinite velocity for a few ticks: the kernel's min/max/abs follow
    # Python's on NaN too (``kernel._max``), so both carry on identically (compared by repr:
    # NaN != NaN)
    ref, fast = _controllers(monkeypatch, {})
    seq = _sequence(random.Random(3), 300, False)
    t_us, est, _ = next(seq)
    ref.engage(t_us, est, ref.weight)
    fast.engage(t_us, est, fast.weight)
    for k, (t_us, est, r) in enumerate(seq):
        if 150 <= k < 153:
            est = dataclasses.replace(est, pos_meas_ned_m=(math.nan, 0.0, -2.0), vel_ned_m_s=(math.inf, 0.0, 0.0))
        a = ref.step(t_us, est, r)
        fast.step_wrench(t_us, est, r)
        assert repr(a) == repr(fast.last_output()), k
