"""The PID's compiled kernel flies the same bits as its Python reference (``pid_kernel``).

Seeded random sequences of estimates and references (large errors, saturations, lost fixes,
repeated estimates, attitudes all round the sphere) step both forms from the same state;
every output and every state entry must be equal, bit for bit.
"""

from __future__ import annotations

import math
import random

import numpy as np
import pytest

from firmware_sim.profile import load_vehicle_profile
from quadsitl import kernels
from quadsitl.control import pid, pid_kernel as K
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile


def _controller(monkeypatch, jit: bool) -> pid.PidController:
    monkeypatch.setenv("QUADSITL_JIT", "1" if jit else "0")
    return pid.make(vehicle_model_from_profile(load_vehicle_profile("iris")), {}, 0.002)


def _unit_quat(rng: random.Random) -> tuple[float, float, float, float]:
    q = [rng.gauss(0.0, 1.0) for _ in range(4)]
    n = math.sqrt(sum(c * c for c in q))
    return q[0] / n, q[1] / n, q[2] / n, q[3] / n


def _inputs(rng: random.Random, t_us: int, te: int) -> tuple:
    big = rng.random() < 0.3  # errors large enough for the square-root branch and the limits
    spread = 20.0 if big else 0.5
    level = rng.random() < 0.5
    q = (1.0, 0.0, 0.0, 0.0) if level else _unit_quat(rng)
    return (t_us,
            *(rng.uniform(-spread, spread) for _ in range(6)),  # position, velocity
            *q, *(rng.uniform(-3.0, 3.0) for _ in range(3)),  # attitude, rate
            te, rng.random() > 0.1,  # position fix valid 90 %
            *(rng.uniform(-spread, spread) for _ in range(9)),  # ref position, velocity, acceleration
            rng.uniform(-math.pi, math.pi), rng.choice((0.0, rng.uniform(-1.0, 1.0))), rng.uniform(-2.0, 2.0))


@pytest.mark.parametrize("seed", range(8))
def test_compiled_pid_step_equals_the_python_step_bit_for_bit(monkeypatch, seed: int) -> None:
    ctrl = _controller(monkeypatch, jit=True)
    assert kernels.jit_enabled() and ctrl._kernel is not K.pid_step
    rng = random.Random(seed)
    s_c, p = ctrl._s, ctrl._p
    s_c[K.ENGAGE_PENDING], s_c[K.ENGAGE_THRUST] = 1.0, rng.uniform(0.0, 20.0)
    s_py = [float(v) for v in s_c]
    p_py = [float(v) for v in p]
    t_us = te = 0
    for _ in range(500):
        t_us += rng.choice((2000, 2000, 2000, 1000, 4000, 100, 50_000))  # clamps at both ends
        if rng.random() < 0.6:
            te = t_us  # else the estimate repeats: no new derivative sample
        if rng.random() < 0.01:
            s_c[K.ENGAGE_PENDING] = s_py[K.ENGAGE_PENDING] = 1.0
        args = _inputs(rng, t_us, te)
        out_c = ctrl._kernel(s_c, p, *args)
        out_py = K.pid_step(s_py, p_py, *args)
        assert out_c == out_py
        assert s_c.tolist() == [float(v) for v in s_py]


def test_python_kernel_flies_when_compiling_is_off(monkeypatch) -> None:
    ctrl = _controller(monkeypatch, jit=False)
    assert ctrl._kernel is K.pid_step and isinstance(ctrl._s, list)
    on = _controller(monkeypatch, jit=True)
    assert isinstance(on._s, np.ndarray)


def test_an_int_input_converts_instead_of_compiling_in_flight(monkeypatch) -> None:
    # A reference written with ints (yaw 0, a position (0, 0, -2)) must not make numba
    # compile a second specialisation mid-flight (seconds of stall): it converts.
    from mission.flat_reference import FlatReference
    from quadsitl.estimation.estimate import StateEstimate

    ctrl = _controller(monkeypatch, jit=True)
    twin = _controller(monkeypatch, jit=True)
    est = StateEstimate(t_us=0, pos_ned_m=(0.1, 0.0, -1.9), vel_ned_m_s=(0.0, 0.0, 0.0), q_ned_frd=(1.0, 0.0, 0.0, 0.0),
                        rate_frd_rad_s=(0.0, 0.0, 0.0), yaw_rad=0.0, pos_meas_ned_m=(0.1, 0.0, -1.9), pos_meas_t_us=0,
                        heading_meas_rad=0.0, attitude_valid=True, position_valid=True)
    signatures = len(ctrl._kernel.signatures)
    got = ctrl.step_wrench(0, est, FlatReference(pos_ned_m=(0, 0, -2), yaw_rad=0))
    want = twin.step_wrench(0, est, FlatReference(pos_ned_m=(0.0, 0.0, -2.0), yaw_rad=0.0))
    assert got == want
    assert len(ctrl._kernel.signatures) == signatures == 1
