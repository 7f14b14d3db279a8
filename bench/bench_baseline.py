"""µs per call of the baseline pieces: estimator on_imu / estimate / on_position, PID step, allocation.

Run: python bench/bench_baseline.py   (machine shared: take the minimum of repeats)
"""

from __future__ import annotations

import dataclasses
import math
import sys
import time
import timeit

from firmware_sim.bus import FixKind, ImuSample, PositionFixSample
from mission.flat_reference import FlatReference
from quadsitl.control.allocation import Allocator
from quadsitl.control.base import WrenchCommand
from quadsitl.control.model import RotorModel, VehicleModel
from quadsitl.estimation.estimator import Estimator, EstimatorConfig


def _model() -> VehicleModel:
    d = 0.25 / math.sqrt(2.0)
    rotors = tuple(
        RotorModel(pos_frd_m=(x, y, 0.0), yaw_torque_sign=s, torque_per_thrust_m=0.016,
                   min_thrust_n=0.0, max_thrust_n=9.0, time_constant_s=0.03)
        for x, y, s in ((d, d, 1), (-d, -d, 1), (d, -d, -1), (-d, d, -1))
    )
    return VehicleModel(mass_kg=1.5, inertia_kg_m2=((0.029, 0, 0), (0, 0.029, 0), (0, 0, 0.055)),
                        gravity_m_s2=9.81, rotors=rotors, max_tilt_rad=math.radians(35))


def _per_call_us(fn, n: int, repeat: int = 5) -> float:
    return min(timeit.repeat(fn, number=n, repeat=repeat)) / n * 1e6


def main() -> int:
    n = 20000
    est = Estimator(EstimatorConfig())
    clock = [0]
    samples = [ImuSample(t_us=1000 * i, accel_frd_m_s2=(0.01, -0.02, -9.8), gyro_frd_rad_s=(0.001, 0.002, -0.001))
               for i in range(6 * n + 120_000)]

    def imu() -> None:
        i = clock[0]
        est.on_imu(samples[i])
        clock[0] = i + 1

    def fix() -> None:
        est.on_position(PositionFixSample(t_us=clock[0] * 1000 - 20000, kind=FixKind.MOCAP,
                                          pos_ned_m=(0.0, 0.0, 0.0), vel_ned_m_s=None,
                                          pos_std_m=0.002, vel_std_m_s=0.1))

    for _ in range(100):
        imu()
    fix()
    for _ in range(100):
        imu()
    t_imu = _per_call_us(imu, n)
    print(f"estimator.on_imu        {t_imu:6.2f} µs")
    print(f"estimator.estimate      {_per_call_us(lambda: est.estimate(clock[0] * 1000), n):6.2f} µs")
    best = math.inf
    for _ in range(5):
        acc = 0.0
        for _ in range(2000):
            for _ in range(10):
                imu()
            t0 = time.perf_counter()
            fix()
            acc += time.perf_counter() - t0
        best = min(best, acc / 2000 * 1e6)
    print(f"estimator.on_position   {best:6.2f} µs  (mocap, 20 ms latency, 100 Hz)")
    assert est.n_stale == 0 and est.n_gated == 0, "bench exercised the wrong path"

    model = _model()
    alloc = Allocator(model)
    w = WrenchCommand(thrust_n=14.7, torque_frd_n_m=(0.1, -0.05, 0.01))
    w_sat = WrenchCommand(thrust_n=34.0, torque_frd_n_m=(0.8, 0.3, 0.2))
    print(f"allocate (feasible)     {_per_call_us(lambda: alloc.allocate(w), n):6.2f} µs")
    print(f"allocate (saturated)    {_per_call_us(lambda: alloc.allocate(w_sat), n):6.2f} µs")

    try:
        from quadsitl.control import pid
    except ImportError:
        print("pid: not available")
        return 0
    ctrl = pid.make(model, {}, 0.002)
    e0 = est.estimate(clock[0] * 1000)
    ctrl.engage(0, e0, model.weight_n)
    ref = FlatReference(pos_ned_m=(1.0, -0.5, -2.0), yaw_rad=0.3)
    t = [0]

    def step() -> None:
        t[0] += 2000
        ctrl.step(t[0], e0, ref)

    print(f"pid.step                {_per_call_us(step, n):6.2f} µs")

    from mission.paths import Circle, MotionCommand, PathReference, PiecewiseProfile

    pref = PathReference(path=Circle(center_ned_m=(0.0, 0.0, -2.0), radius_m=3.0),
                         motion=MotionCommand(speed=PiecewiseProfile(values=(2.0,))))
    e1 = dataclasses.replace(est.estimate(clock[0] * 1000), pos_ned_m=(3.05, 0.1, -2.0))  # near the path

    def step_path() -> None:
        t[0] += 2000
        ctrl.step(t[0], e1, pref)

    print(f"pid.step (path ref)     {_per_call_us(step_path, n // 4):6.2f} µs  (projection onto a circle)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
