"""Synthetic sensor streams from analytic truth, for the estimator tests (seeded noise)."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from firmware_sim.bus import BaroSample, FixKind, ImuSample, MagSample, PositionFixSample
from firmware_sim.rotations import Quat, Vec3, quat_from_rotvec, quat_mul, quat_rotate_inv, quat_to_euler

G = 9.81


@dataclass(frozen=True)
class Truth:
    pos: Vec3
    vel: Vec3
    acc: Vec3
    q: Quat
    rate: Vec3


TruthFn = Callable[[float], Truth]


def constant_attitude(q: Quat, pos: Vec3 = (0.0, 0.0, 0.0)) -> TruthFn:
    return lambda t: Truth(pos, (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), q, (0.0, 0.0, 0.0))


def constant_rate(q0: Quat, rate: Vec3) -> TruthFn:
    def f(t: float) -> Truth:
        q = quat_mul(q0, quat_from_rotvec((rate[0] * t, rate[1] * t, rate[2] * t)))
        return Truth((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), q, rate)

    return f


def constant_acceleration(q: Quat, acc: Vec3, vel0: Vec3 = (0.0, 0.0, 0.0),
                          pos0: Vec3 = (0.0, 0.0, 0.0)) -> TruthFn:
    def f(t: float) -> Truth:
        pos = tuple(p + v * t + 0.5 * a * t * t for p, v, a in zip(pos0, vel0, acc))
        vel = tuple(v + a * t for v, a in zip(vel0, acc))
        return Truth(pos, vel, acc, q, (0.0, 0.0, 0.0))  # type: ignore[arg-type]

    return f


@dataclass
class Streams:
    imu_period_us: int = 1000
    gyro_noise: float = 0.0  # per-sample σ, rad/s
    accel_noise: float = 0.0  # per-sample σ, m/s²
    gyro_bias: Vec3 = (0.0, 0.0, 0.0)
    accel_bias: Vec3 = (0.0, 0.0, 0.0)
    fix_period_us: int | None = 10_000
    fix_latency_us: int = 0
    fix_kind: FixKind = FixKind.MOCAP
    fix_std: float = 0.002
    vel_std: float = 0.1
    mag_period_us: int | None = 20_000
    mag_latency_us: int = 0
    mag_noise: float = 0.0
    baro_period_us: int | None = None
    baro_std: float = 0.0
    seed: int = 1


def run(est, truth: TruthFn, t_end_s: float, st: Streams, *, t0_us: int = 0,
        on_step: Callable[[int], None] | None = None,
        imu_dropout: tuple[int, int] | None = None,
        fix_dropout: tuple[int, int] | None = None) -> None:
    """Feed ``est`` the sensor streams of ``truth`` from t0 to t_end (simulated µs)."""
    rng = np.random.default_rng(st.seed)
    t_us = t0_us
    end = int(t_end_s * 1e6)
    while t_us <= end:
        ts = t_us * 1e-6
        tr = truth(ts)
        drop_imu = imu_dropout is not None and imu_dropout[0] <= t_us < imu_dropout[1]
        if t_us % st.imu_period_us == 0 and not drop_imu:
            f = quat_rotate_inv(tr.q, (tr.acc[0], tr.acc[1], tr.acc[2] - G))
            gn = rng.normal(0.0, st.gyro_noise, 3) if st.gyro_noise else (0.0, 0.0, 0.0)
            an = rng.normal(0.0, st.accel_noise, 3) if st.accel_noise else (0.0, 0.0, 0.0)
            est.on_imu(ImuSample(
                t_us=t_us,
                accel_frd_m_s2=tuple(float(f[i] + st.accel_bias[i] + an[i]) for i in range(3)),
                gyro_frd_rad_s=tuple(float(tr.rate[i] + st.gyro_bias[i] + gn[i]) for i in range(3)),
            ))
        drop_fix = fix_dropout is not None and fix_dropout[0] <= t_us < fix_dropout[1]
        if st.fix_period_us and t_us % st.fix_period_us == 0 and not drop_fix and t_us >= st.fix_latency_us:
            tm = t_us - st.fix_latency_us
            trm = truth(tm * 1e-6)
            noise = rng.normal(0.0, st.fix_std, 3)
            gps = st.fix_kind is FixKind.GPS
            est.on_position(PositionFixSample(
                t_us=tm, kind=st.fix_kind,
                pos_ned_m=tuple(float(trm.pos[i] + noise[i]) for i in range(3)),
                vel_ned_m_s=tuple(float(v) for v in trm.vel) if gps else None,
                pos_std_m=st.fix_std, vel_std_m_s=st.vel_std,
            ))
        if st.mag_period_us and t_us % st.mag_period_us == 0 and t_us >= st.mag_latency_us:
            tm = t_us - st.mag_latency_us
            yaw = quat_to_euler(truth(tm * 1e-6).q)[2]
            if st.mag_noise:
                yaw += float(rng.normal(0.0, st.mag_noise))
            est.on_mag(MagSample(t_us=tm, heading_rad=yaw, field_frd_gauss=(0.2, 0.0, 0.4)))
        if st.baro_period_us and t_us % st.baro_period_us == 0:
            alt = -tr.pos[2] + (float(rng.normal(0.0, st.baro_std)) if st.baro_std else 0.0)
            est.on_baro(BaroSample(t_us=t_us, pressure_pa=101325.0, alt_m=alt, temperature_c=15.0))
        if on_step is not None:
            on_step(t_us)
        t_us += 1000


def att_error_rad(q_est: Quat, q_true: Quat) -> float:
    """Angle of the rotation between two attitudes."""
    d = abs(sum(a * b for a, b in zip(q_est, q_true)))
    return 2.0 * math.acos(min(1.0, d))
