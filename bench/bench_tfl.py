"""µs per TFL controller step (projection + jets + D + solve + guards), compiled and Python
kernels, and the real-time factor of path flights (TFL and the PID's path follower).

Run: python bench/bench_tfl.py [N] [--seconds S] [--no-flights]
Steps the controller on a fixed set of states near each path (the paper's quartic, a circle,
a closed waypoint spline) and prints the best-of-5 cost per step (``step``, with its message;
``step_wrench``, what the flight stack calls per tick, the message built when read), with the compiled kernels
and with the Python ones (``QUADSITL_JIT=0``), plus the cost of the pieces (``project``, and
the outputs with D: ``tfl.kernels.measure``) to show where the time goes. Then it flies S simulated seconds of each
``mission/examples/tfl-*.yaml`` path scenario and of RotorPy's circle as a path
(``bench/scenarios/rotorpy-circle-tfl.yaml``) in the ``quadsitl fly`` loop (lockstep), with
TFL and with the PID, and prints the real-time factor. Every figure is process CPU time
(``time.process_time``): other processes' load on a shared machine does not count.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import os
import time
from pathlib import Path

from firmware_sim.rotations import quat_from_euler, quat_to_dcm
from mission.paths import (
    Circle,
    MotionCommand,
    MotionMode,
    PathReference,
    PiecewiseProfile,
    PolyGraph,
    WaypointSpline,
    YawCommand,
    YawMode,
    project,
)
from quadsitl.control.model import RotorModel, VehicleModel
from quadsitl.control.tfl import kernels as tk, make
from quadsitl.control.tfl.outputs import yaw_code
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.kernels import compiled, jit_enabled
from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]


def _model() -> VehicleModel:
    rotors = tuple(RotorModel(pos_frd_m=(0.3 * math.cos(a), 0.3 * math.sin(a), 0.0), yaw_torque_sign=s,
                              torque_per_thrust_m=1.0, min_thrust_n=-100.0, max_thrust_n=100.0,
                              time_constant_s=0.02)
                   for a, s in ((0.0, 1), (0.5 * math.pi, -1), (math.pi, 1), (1.5 * math.pi, -1)))
    return VehicleModel(mass_kg=1.0, inertia_kg_m2=((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0)), gravity_m_s2=9.8,
                        rotors=rotors, max_tilt_rad=0.6,
                        linear_drag_frd_n_s_m=(0.555, 0.555, 0.1))  # the iris's: exercises the drag model


def _estimates(path, n: int) -> list[StateEstimate]:
    out = []
    for i in range(n):
        lam = 0.3 + 2.0 * i / n
        p0 = path.derivs(lam, 0)[0]
        p = (p0[0] + 0.01, p0[1] - 0.02, p0[2] + 0.01)
        q = quat_from_euler(0.02, -0.03, 0.1)
        out.append(StateEstimate(t_us=i * 2000, pos_ned_m=p, vel_ned_m_s=(1.0, 0.1, 0.0), q_ned_frd=q,
                                 rate_frd_rad_s=(0.01, -0.02, 0.03), yaw_rad=0.1, pos_meas_ned_m=p,
                                 pos_meas_t_us=i * 2000, heading_meas_rad=0.1, attitude_valid=True,
                                 position_valid=True))
    return out


def _time(fn, n: int) -> float:
    best = math.inf
    for _ in range(5):
        t0 = time.process_time()
        fn()
        best = min(best, (time.process_time() - t0) / n)
    return best * 1e6


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("n", nargs="?", type=int, default=2000, help="steps per timed run")
    ap.add_argument("--seconds", type=float, default=10.0, help="simulated seconds per path flight")
    ap.add_argument("--no-flights", action="store_true")
    args = ap.parse_args()
    n = args.n
    paths = {
        "paper quartic": (PolyGraph(coeffs=(0.0, -0.6, 0.11, -0.006, 1e-4), z_m=-3.0, x_range_m=(-20, 50)),
                          YawCommand(mode=YawMode.SINE)),
        "circle": (Circle(center_ned_m=(0, 0, -2), radius_m=5.0), YawCommand(mode=YawMode.TANGENT)),
        "closed spline": (WaypointSpline(waypoints_ned_m=((0, 0, -2), (10, 0, -2), (12, 8, -4), (2, 10, -3)),
                                         closed=True), YawCommand(mode=YawMode.TANGENT)),
    }
    for jit in ("1", "0"):
        os.environ["QUADSITL_JIT"] = jit  # read when a controller builds its kernels
        kind = "compiled kernels" if jit == "1" else "Python kernels (QUADSITL_JIT=0)"
        print(f"TFL controller step, µs of CPU, {kind} (best of 5 runs of {n if jit == '1' else n // 4} steps)")
        for name, (path, yaw) in paths.items():
            _bench_path(name, path, yaw, n if jit == "1" else n // 4)
    os.environ.pop("QUADSITL_JIT")
    if not args.no_flights:
        _bench_flights(args.seconds)


def _bench_flights(seconds: float) -> None:
    """Real-time factor (CPU) of each path example flown by TFL and by the PID."""
    print(f"path flights, real-time factor on CPU time ({seconds:g} simulated s each, quadsitl fly loop)")
    for path in [*sorted((ROOT / "mission/examples").glob("tfl-*.yaml")), ROOT / "bench/scenarios/rotorpy-circle-tfl.yaml"]:
        sc = dataclasses.replace(load_scenario(path), duration_s=seconds)
        for ctrl in ("tfl", "pid"):
            flight = build_flight(sc, controller=ctrl)  # compiles (or loads) the kernels here
            t0 = time.process_time()
            m = fly(flight)
            cpu = time.process_time() - t0
            print(f"  {path.stem:18s} {ctrl:4s} {seconds / cpu:7.1f}×   (crashed: {m['crashed']})", flush=True)


def _bench_path(name: str, path, yaw, n: int) -> None:
    """One path's timings: the step, the projection alone, and the outputs with D."""
    ref = PathReference(path=path, motion=MotionCommand(mode=MotionMode.SPEED,
                                                        speed=PiecewiseProfile(values=(1.0,))), yaw=yaw)
    ests = _estimates(path, n)
    ctrl = make(_model(), {}, 0.002)
    ctrl.engage(0, ests[0], 9.8)

    def run_step():
        for e in ests:
            ctrl.step(e.t_us, e, ref)

    def run_wrench():  # what the flight stack calls per tick: the message built only when read
        for e in ests:
            ctrl.step_wrench(e.t_us, e, ref)

    def run_proj():
        lam = None
        for e in ests:
            lam = project(path, e.pos_ned_m, lam).lam

    pr = project(path, ests[0].pos_ned_m)
    R = quat_to_dcm(ests[0].q_ned_frd)
    J = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    data = path.kernel_arrays if jit_enabled() else path.kernel_data
    mode, par = yaw_code(yaw)
    args = (data, path.unit_speed, pr.lam, pr.g_lam, ests[0].pos_ned_m, (1.0, 0.1, 0.0), R, (0.01, -0.02, 0.03),
            9.8, 0.0, 1.0, 9.8, J, J, mode, par, True, (0.555, 0.555, 0.1), True, (0.1, -0.2, 0.05))
    measure = compiled(tk.measure, *args)  # the outputs with D alone (the controller's kernel inlines it)

    def run_eval():
        for _ in range(n):
            measure(*args)

    print(f"  {name:14s}  step {_time(run_step, n):7.1f}   step_wrench {_time(run_wrench, n):7.1f}"
          f"   projection {_time(run_proj, n):6.1f}"
          f"   outputs+D {_time(run_eval, n):6.1f}")


if __name__ == "__main__":
    main()
