"""The estimator's compiled kernels fly the same bits as their Python reference
(``estimation/propagation.py``, ``position_kf.py``, ``attitude.py``): per kernel on seeded
random states, and the whole
estimator (propagation, fixes, baro, heading, published estimates) on a noisy flight."""

from __future__ import annotations

import importlib.util
import math
import random
import sys
from pathlib import Path

import numpy as np
import pytest

from firmware_sim.bus import FixKind
from firmware_sim.rotations import quat_from_euler
from quadsitl import kernels
from quadsitl.estimation import propagation as P
from quadsitl.estimation.attitude import correct_heading
from quadsitl.estimation.estimator import Estimator, EstimatorConfig
from quadsitl.estimation.position_kf import correct, correct_axes, propagate_covariance

_spec = importlib.util.spec_from_file_location("est_synthetic_k", Path(__file__).with_name("synthetic.py"))
syn = importlib.util.module_from_spec(_spec)
sys.modules["est_synthetic_k"] = syn
_spec.loader.exec_module(syn)

CFG = EstimatorConfig(gravity_m_s2=syn.G)


def _random_state(rng: random.Random) -> list[float]:
    x = [rng.uniform(-3.0, 3.0) for _ in range(P.N_STATE)]
    for axis in range(3):  # a covariance: positive definite, some small, some large
        i = P.COV + 6 * axis
        a = [[rng.gauss(0.0, rng.choice((0.01, 1.0))) for _ in range(3)] for _ in range(3)]
        m = [[sum(a[r][k] * a[c][k] for k in range(3)) + (1e-6 if r == c else 0.0) for c in range(3)] for r in range(3)]
        x[i + P.P00], x[i + P.P01], x[i + P.P02] = m[0]
        x[i + P.P11], x[i + P.P12], x[i + P.P22] = m[1][1], m[1][2], m[2][2]
    q = [rng.gauss(0.0, 1.0) for _ in range(4)]
    n = math.sqrt(sum(v * v for v in q))
    x[P.W], x[P.X], x[P.Y], x[P.Z] = (v / n for v in q)
    for i in (P.BX, P.BY, P.BZ):
        x[i] *= 0.01  # within the bias limit, mostly
    return x


@pytest.mark.parametrize("seed", range(4))
def test_compiled_propagation_equals_the_python_kernel_bit_for_bit(seed: int) -> None:
    assert kernels.jit_enabled()
    est = Estimator(CFG)  # holds the compiled kernels and the constants
    assert est._propagate_kernel is not P.propagate and est._extrapolate is not P.extrapolate
    c = est._c
    c_py = [float(v) for v in c]
    rng = random.Random(seed)
    for _ in range(400):
        x_py = _random_state(rng)
        x_c = np.array(x_py)
        g = 9.81 if rng.random() < 0.7 else rng.uniform(0.0, 20.0)  # near 1 g: the gate and rest test pass
        dt = rng.choice((0.004, 0.001, 0.0037, rng.uniform(1e-4, 0.05)))
        f = [rng.gauss(0.0, 0.3) * dt for _ in range(3)]
        f[2] -= g * dt
        gyro = [rng.gauss(0.0, 0.05 if rng.random() < 0.5 else 2.0) * dt for _ in range(3)]
        args = (*gyro, *f, dt, rng.choice((1, 4, 10)), *(rng.uniform(-2.0, 2.0) for _ in range(3)),
                rng.random() < 0.5, rng.random() < 0.5)
        assert est._propagate_kernel(x_c, c, *args) == P.propagate(x_py, c_py, *args)
        assert x_c.tolist() == x_py
        # one sample that is the whole batch: its sums formed from zero, its own gyro the newest
        n, flags = rng.choice((1, 4)), args[-2:]
        sums = tuple(0.0 + v * dt for v in (*gyro, *f))
        assert est._propagate_sample(x_c, c, *gyro, *f, dt, n, *flags) == P.propagate(x_py, c_py, *sums, dt, n, *gyro,
                                                                                        *flags)
        assert x_c.tolist() == x_py
        d = rng.choice((0.0, 0.002, rng.uniform(0.0, 0.05)))
        assert est._extrapolate(x_c, d) == P.extrapolate(x_py, d)


def _fly(monkeypatch, jit: bool, kind: FixKind) -> list:
    monkeypatch.setenv("QUADSITL_JIT", "1" if jit else "0")
    est = Estimator(CFG, initial_pos_ned_m=(0.5, -0.2, 0.0), initial_yaw_rad=0.3)
    assert (est._propagate_kernel is P.propagate) is not jit
    truth = syn.constant_acceleration(quat_from_euler(0.05, -0.08, 0.4), (0.4, -0.3, -0.2))
    st = syn.Streams(gyro_noise=0.003, accel_noise=0.03, gyro_bias=(0.01, -0.004, 0.002), fix_kind=kind,
                     fix_latency_us=20_000, mag_noise=0.01, mag_latency_us=8000, baro_period_us=20_000,
                     baro_std=0.05, seed=5)
    out: list = []
    syn.run(est, truth, 6.0, st, on_step=lambda t: out.append(est.estimate(t)) if t % 2000 == 0 else None,
            fix_dropout=(3_000_000, 3_700_000))
    return out


@pytest.mark.parametrize("kind", [FixKind.MOCAP, FixKind.GPS])
def test_the_whole_estimator_flies_the_same_bits_compiled_and_in_python(monkeypatch, kind: FixKind) -> None:
    compiled_run = _fly(monkeypatch, True, kind)
    python_run = _fly(monkeypatch, False, kind)
    assert len(compiled_run) == 3001
    assert compiled_run == python_run
    assert all(type(v) is float for v in compiled_run[-1].pos_ned_m + compiled_run[-1].q_ned_frd)


@pytest.mark.parametrize("batch_s", [0.004, 0.0])
def test_a_sample_that_is_a_whole_batch_propagates_as_through_the_sums(batch_s: float) -> None:
    """IMU samples 4 ms apart, each one a batch (and with ``imu_batch_s`` 0): propagated in one
    call (``propagate_sample``) or through the sums, as batches of several samples are: the
    same estimates, every 2 ms, through fixes, a dropout, heading and baro."""
    runs = []
    for sample_batches in (True, False):
        est = Estimator(EstimatorConfig(gravity_m_s2=syn.G, imu_batch_s=batch_s), initial_pos_ned_m=(0.5, -0.2, 0.0))
        est._sample_batches = sample_batches
        truth = syn.constant_acceleration(quat_from_euler(0.05, -0.08, 0.4), (0.4, -0.3, -0.2))
        st = syn.Streams(imu_period_us=4000, gyro_noise=0.003, accel_noise=0.03, gyro_bias=(0.01, -0.004, 0.002),
                         fix_kind=FixKind.GPS, fix_latency_us=20_000, mag_noise=0.01, mag_latency_us=8000,
                         baro_period_us=20_000, baro_std=0.05, seed=7)
        out: list = []
        syn.run(est, truth, 4.0, st, fix_dropout=(2_000_000, 2_600_000),
                on_step=lambda t, est=est, out=out: out.append(est.estimate(t)) if t % 2000 == 0 else None)
        runs.append(out)
    assert len(runs[0]) == 2001 and runs[0] == runs[1]


@pytest.mark.parametrize("seed", range(4))
def test_compiled_corrections_equal_the_python_kernels_bit_for_bit(seed: int) -> None:
    est = Estimator(CFG)
    c, c_py = est._c, [float(v) for v in est._c]
    assert est._correct_kernel is not correct and est._heading_kernel is not correct_heading
    rng = random.Random(100 + seed)
    for _ in range(300):
        x_py = _random_state(rng)
        x_c = np.array(x_py)
        t_s = rng.choice((0.0, 0.01, rng.uniform(0.0, 1.0)))
        est._propagate_cov_kernel(x_c, c, t_s)
        propagate_covariance(x_py, c_py, t_s)
        assert x_c.tolist() == x_py
        args = (rng.randrange(3), rng.randrange(2), rng.gauss(0.0, rng.choice((0.01, 3.0))),
                rng.choice((1e-8, 1e-4, 0.3)), rng.uniform(0.0, 0.2), rng.random() < 0.7)
        assert est._correct_kernel(x_c, c, *args) == correct(x_py, c_py, *args)
        assert x_c.tolist() == x_py
        args = (rng.uniform(-math.pi, math.pi), rng.uniform(0.0, 1.0), rng.choice((0.0, rng.uniform(0.0, 0.01))))
        assert est._heading_kernel(x_c, c, *args) == correct_heading(x_py, c_py, *args)
        assert x_c.tolist() == x_py
        # a fix's three axes in one call: compiled as in Python, and as ``correct`` axis by axis
        big = rng.choice((0.01, 3.0))
        args = (rng.randrange(2), rng.gauss(0.0, big), rng.gauss(0.0, big), rng.gauss(0.0, big),
                rng.choice((1e-8, 1e-4, 0.3)), rng.uniform(0.0, 0.2), rng.random() < 0.7)
        kind, innovs, rest = args[0], args[1:4], args[4:]
        x_each = list(x_py)
        each = sum((correct(x_each, c_py, axis, kind, innovs[axis], *rest) for axis in range(3)), ())
        assert est._correct_axes_kernel(x_c, c, *args) == correct_axes(x_py, c_py, *args) == each
        assert x_c.tolist() == x_py == x_each


def test_the_history_yaw_is_the_yaw_of_the_whole_state() -> None:
    """``StateHistory.yaw_at`` (what the magnetometer compares with) is ``state_at``'s yaw, bit
    for bit, at the measurement times the sensors ask for and between the entries."""
    est = Estimator(CFG, initial_pos_ned_m=(0.5, -0.2, 0.0))
    truth = syn.constant_rate(quat_from_euler(0.02, -0.03, 0.3), (0.0, 0.0, 0.4))
    st = syn.Streams(gyro_noise=0.003, accel_noise=0.03, fix_kind=FixKind.GPS, fix_latency_us=20_000,
                     mag_noise=0.02, mag_latency_us=8000, baro_period_us=20_000, baro_std=0.05, seed=3)
    compared = []

    def check(t_us: int) -> None:
        h = est.history
        if t_us % 10_000 == 0 and h.log and any(c[2] == 3 for c in h.log):
            for t_m in (t_us - 30_000, t_us - 8000, t_us - 8500, t_us):
                compared.append((h.yaw_at(t_m), h.state_at(t_m)[6]))

    syn.run(est, truth, 3.0, st, on_step=check)
    assert len(compared) > 400
    assert all(a == b for a, b in compared)
