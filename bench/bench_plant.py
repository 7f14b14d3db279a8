"""Plant benchmark: real-time factor of the simulator alone, and what one tick costs.

Runs the vehicle (physics at 1 kHz) with every sensor polled at its profile rate, under an
open-loop hover command, in lockstep as fast as the CPU allows; then times each piece of a
tick on its own. Timings are wall-clock on a shared machine: rerun for stable figures.

    python bench/bench_plant.py [--profile iris] [--seconds 20] [--repeat 3] [--quick]

``--quick`` (what the test runs): 0.5 s simulated once, and each piece timed over 1 % of the
calls, best of 3: the same figures, noisier.
"""

from __future__ import annotations

import argparse
import time
import timeit

from firmware_sim.bus import ActuatorCommand, SensorId
from firmware_sim.environment import DrydenConfig, WindConfig
from firmware_sim.profile import load_vehicle_profile
from firmware_sim.rigid_body import make_physics
from firmware_sim.simulator import Simulator


def run_plant(profile, wind: WindConfig, seconds: float, poll_truth: bool = False) -> float:
    """Return wall seconds to simulate ``seconds`` of flight (physics + all sensors)."""
    h = profile.hover_thrust_per_rotor_n
    sim = Simulator(profile, wind=wind, seed=1, initial_pos_ned_m=(0.0, 0.0, -2.0),
                    initial_rotor_thrust_n=(h,) * len(profile.rotors))
    cmd = ActuatorCommand(t_us=0, rotor_thrust_n=(h,) * len(profile.rotors))
    sensors = [(sid, sim.sensor_period_us(sid)) for sid in SensorId]
    n = round(seconds * 1e6 / sim.physics_period_us)
    poll, step = sim.poll, sim.step_physics
    t0 = time.perf_counter()
    t = 0
    for _ in range(n):
        for sid, period in sensors:
            if t % period == 0:
                poll(sid, t)
        step(t, cmd)
        if poll_truth:
            _ = sim.truth  # the property builds the true state, as a run's observers make it
        t += 1000
    return time.perf_counter() - t0


def breakdown(profile, quick: bool = False) -> list[tuple[str, float, float]]:
    """(piece, µs per call, calls per simulated second); ``quick``: 1 % of the calls, best of 3."""

    def per_call_us(fn, number: int) -> float:
        number, repeat = (max(1, number // 100), 3) if quick else (number, 7)
        return min(timeit.repeat(fn, number=number, repeat=repeat)) / number * 1e6

    h = profile.hover_thrust_per_rotor_n
    nrot = len(profile.rotors)
    sim = Simulator(profile, seed=1, initial_pos_ned_m=(0.0, 0.0, -2.0), initial_rotor_thrust_n=(h,) * nrot)
    s = sim.state
    rk4, k, kr = sim._rk4, sim._k, sim._kr
    rows = []
    rows.append(("RK4 step (4 derivative evaluations)",
                 per_call_us(lambda: rk4(s, 4 * h, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.001, k), 50_000), 1000))
    sf = sim._specific_force
    rows.append(("specific force (the IMU's raw truth, compiled)",
                 per_call_us(lambda: sf(s, 4 * h, 0.0, 0.0, 0.0, k), 100_000), 1000))
    d = profile.drag
    py, k_py, _ = make_physics(profile.mass_kg, profile.inertia_kg_m2, profile.gravity_m_s2, d.linear_frd_n_s_m,
                         d.quadratic_frd_n_s2_m2, d.angular_frd_n_m_s_rad, sim._rotors.kernel_source, sim._rotors.kernel_constants, jit=False)
    sf_py = py["specific_force"]
    rows.append(("specific force, the same in Python (jit=False; not run)",
                 per_call_us(lambda: sf_py(s, 4 * h, 0.0, 0.0, 0.0, k_py), 100_000), 0))
    imu_raw, f0 = sim.sensors.imu_raw, (0.0, 0.0, -9.8)
    ti = [0]

    def raw_sample():
        ti[0] += 1000
        imu_raw(ti[0], s, f0)

    rows.append(("IMU raw sample (sums for the 250 Hz mean)", per_call_us(raw_sample, 100_000),
                 1e6 / sim.sensors.imu_raw_period_us))
    cmd_t = (h,) * nrot
    bank = sim._rotors
    rotor_step, physics = sim._rotor_step, sim._physics
    rows.append(("rotor lag + limits + wrench (compiled)",
                 per_call_us(lambda: rotor_step(bank.state, bank.loss, cmd_t, kr), 50_000), 1000))
    rows.append(("motors+RK4+specific force, one call (flown; not again)",
                 per_call_us(lambda: physics(s, bank.state, bank.loss, cmd_t, 0.0, 0.0, 0.0, 0.001, k, kr),
                             50_000), 0))
    rows.append(("wind, steady", per_call_us(lambda: sim._wind.wind_ned(0), 100_000), 1000))
    turb = Simulator(profile, wind=WindConfig(dryden=DrydenConfig(intensity_m_s=1.0)), seed=1)
    tt = [0]

    def wind_turb():
        tt[0] += 1000
        return turb._wind.wind_ned(tt[0])

    rows.append(("wind, Dryden (100 Hz update, amortised)", per_call_us(wind_turb, 50_000), 1000))
    cmd = ActuatorCommand(t_us=0, rotor_thrust_n=cmd_t)
    sim2 = Simulator(profile, seed=1, initial_pos_ned_m=(0.0, 0.0, -2.0), initial_rotor_thrust_n=cmd_t)
    tp = [0]

    def step():
        sim2.step_physics(tp[0], cmd)
        tp[0] += 1000

    rows.append(("step_physics total (the pieces above + ground + bookkeeping)", per_call_us(step, 20_000), 1000))
    for sid in SensorId:
        period = sim.sensor_period_us(sid)
        k = [0]

        def poll(sid=sid, period=period, k=k):
            k[0] += period
            sim.poll(sid, k[0])
            sim._sf = None  # force the specific-force recomputation each IMU sample, as in a run

        rows.append((f"poll {sid.value} (measure + noise + sample)", per_call_us(poll, 20_000), 1e6 / period))
    rows.append(("ActuatorCommand construction (the caller's)",
                 per_call_us(lambda: ActuatorCommand(t_us=0, rotor_thrust_n=cmd_t), 100_000), 1000))

    def truth():
        sim._truth = None
        return sim.truth

    rows.append(("truth (TrueState build, if read every tick)", per_call_us(truth, 50_000), 0))
    return rows


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--profile", default="iris")
    ap.add_argument("--seconds", type=float, default=None, help="simulated seconds per run (default 20; --quick 0.5)")
    ap.add_argument("--repeat", type=int, default=None, help="runs per case, best kept (default 3; --quick 1)")
    ap.add_argument("--quick", action="store_true", help="a short run: the same figures, noisier")
    args = ap.parse_args()
    if args.seconds is None:
        args.seconds = 0.5 if args.quick else 20.0
    if args.repeat is None:
        args.repeat = 1 if args.quick else 3
    profile = load_vehicle_profile(args.profile)
    print(f"plant benchmark: profile {profile.name}, physics 1000 Hz, sensors "
          + ", ".join(f"{sid.value} {1e6 / Simulator(profile).sensor_period_us(sid):g} Hz" for sid in SensorId))
    cases = [("calm air", WindConfig(), False),
             ("Dryden turbulence", WindConfig(dryden=DrydenConfig(intensity_m_s=1.0)), False),
             ("calm air, truth read every tick", WindConfig(), True)]
    for label, wind, truth in cases:
        wall = min(run_plant(profile, wind, args.seconds, truth) for _ in range(args.repeat))
        print(f"  {label:34s}: {args.seconds:g} s simulated in {wall:.3f} s wall -> "  # best of --repeat
              f"real-time factor {args.seconds / wall:6.1f}x  ({wall / args.seconds * 1e3:.1f} µs per tick)")
    print(f"cost per simulated second, by piece (best of {3 if args.quick else 7}; pieces are timed alone, so the")
    print("components of step_physics need not add up exactly to its total on a busy machine):")
    total = 0.0
    for name, us, per_s in breakdown(profile, args.quick):
        share = us * per_s
        if name.startswith(("step_physics", "poll")):
            total += share
        print(f"  {name:62s} {us:7.2f} µs x {per_s:6g}/s = {share / 1e3:6.2f} ms/s")
    print(f"  (step_physics + sensor polls ≈ {total / 1e3:.1f} ms per simulated second, "
          f"i.e. ≈ {1e6 / total:.0f}x real time before the caller's loop overhead)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
