"""RotorPy's standard circle against `quadsitl fly` on the same circle, side by side.

    pip install -e ".[bench]"        # RotorPy 3.0.0 (this script installs nothing)
    python bench/bench_rotorpy.py [--controller pid|gpi|tfl ...] [--repeat N] [--seconds S]

RotorPy: its ``Environment`` with the Crazyflie ``Multirotor`` (aerodynamics on, as in its
examples), its ``SE3Control`` and ``ThreeDCircularTraj`` of radius 2 m at 2.5 m/s, stepped
at 100 Hz for 20 s from a point on the circle (``sim_rate=100``, no plots, no animation).
quadsitl: ``quadsitl fly`` of ``bench/rotorpy_circle.yaml`` (the same circle as a trajectory,
for the PID and GPI) or ``bench/rotorpy_circle_path.yaml`` (as a path, for TFL) — the whole
flight stack, estimator 250 Hz, controller 500 Hz, physics 1 kHz, sensors with noise.

The two are run alternately, N times per controller; each run prints its real-time factor on
wall time and on process CPU time (what the loop costs, whatever else the machine runs), and
each pair its ratio quadsitl / RotorPy. The last lines give the median ratios.
"""

from __future__ import annotations

import argparse
import dataclasses
import math
import statistics
import sys
import time
from pathlib import Path

from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
SCENARIOS = {"pid": "rotorpy_circle.yaml", "gpi": "rotorpy_circle.yaml", "tfl": "rotorpy_circle_path.yaml"}
RADIUS_M, SPEED_M_S = 2.0, 2.5


def _rotorpy_flight(seconds: float):
    """A callable that flies RotorPy's circle once (built anew, as its examples do)."""
    try:
        import numpy as np
        from rotorpy.controllers.quadrotor_control import SE3Control
        from rotorpy.environments import Environment
        from rotorpy.trajectories.circular_traj import ThreeDCircularTraj
        from rotorpy.vehicles.crazyflie_params import quad_params
        from rotorpy.vehicles.multirotor import Multirotor
    except ImportError as exc:
        sys.exit(f"RotorPy is not installed ({exc}): pip install -e \".[bench]\"")

    freq_hz = SPEED_M_S / (2.0 * math.pi * RADIUS_M)

    def run() -> float:
        start = {"x": np.array([RADIUS_M, 0.0, 0.0]), "v": np.zeros(3), "q": np.array([0.0, 0.0, 0.0, 1.0]),
                 "w": np.zeros(3), "wind": np.zeros(3), "rotor_speeds": np.full(4, 1788.53)}
        env = Environment(vehicle=Multirotor(quad_params, initial_state=start), controller=SE3Control(quad_params),
                          trajectory=ThreeDCircularTraj(radius=np.array([RADIUS_M, RADIUS_M, 0.0]),
                                                        freq=np.array([freq_hz, freq_hz, 0.0])),
                          sim_rate=100)
        res = env.run(t_final=seconds, plot=False, animate_bool=False, verbose=False)
        err = np.linalg.norm(res["state"]["x"] - res["flat"]["x"], axis=1)
        return float(np.sqrt(np.mean(err[len(err) // 4:] ** 2)))

    return run


def quadsitl_flight(ctrl: str, seconds: float):
    """A callable that flies `quadsitl fly` on the same circle once with ``ctrl``; its metrics."""
    sc = dataclasses.replace(load_scenario(ROOT / "bench" / SCENARIOS[ctrl]), duration_s=seconds)
    return lambda: fly(build_flight(sc, controller=ctrl))


def _timed(fn) -> tuple[float, float, object]:
    w0, c0 = time.perf_counter(), time.process_time()
    out = fn()
    return time.perf_counter() - w0, time.process_time() - c0, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--controller", nargs="+", choices=sorted(SCENARIOS), default=["pid", "gpi", "tfl"])
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--seconds", type=float, default=20.0)
    args = ap.parse_args()
    rotorpy = _rotorpy_flight(args.seconds)
    rotorpy()  # imports and first-call costs out of the timing
    medians = {}
    for ctrl in args.controller:
        ours = quadsitl_flight(ctrl, args.seconds)
        quadsitl_flight(ctrl, 0.1)()  # kernels compiled or loaded now
        ratios_wall, ratios_cpu = [], []
        for k in range(args.repeat):
            rw, rc, rms_r = _timed(rotorpy)
            qw, qc, m = _timed(ours)
            s = args.seconds
            ratios_wall.append(rw / qw)
            ratios_cpu.append(rc / qc)
            print(f"[{ctrl} {k + 1}/{args.repeat}] RotorPy {s / rw:5.1f}× wall {s / rc:5.1f}× CPU (rms {rms_r:.3f} m) | "
                  f"quadsitl {s / qw:6.1f}× wall {s / qc:6.1f}× CPU (rms {m['rms_pos_err_m']:.3f} m) | "
                  f"ratio {rw / qw:5.1f}× wall {rc / qc:5.1f}× CPU", flush=True)
        medians[ctrl] = (statistics.median(ratios_wall), statistics.median(ratios_cpu))
    for ctrl, (w, c) in medians.items():
        print(f"{ctrl}: quadsitl fly / RotorPy, median of {args.repeat}: {w:.1f}× (wall), {c:.1f}× (CPU)")


if __name__ == "__main__":
    main()
