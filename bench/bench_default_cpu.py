"""What the default controllers cost: CPU per simulated second of the daemon's vehicle flying
the PID baseline (QS_CTRL and QS_CTRL_GND 0) against the defaults (3: GPI trajectories, TFL
paths), on the same flights.

    python bench/bench_default_cpu.py              # three flights, the best of 2 runs each
    python bench/bench_default_cpu.py --quick      # what the test runs: one short flight, 1 run

The daemon's vehicle is built in process and flown in lockstep (``Daemon`` built, never
started: no sockets), its link ticked every 20 ms as the daemon does; the figure is
``time.process_time`` over simulated time, so it says what the code costs on a machine other
jobs load. Flights, on GPS: the commander's own moves (take-off, a goto, an offboard target,
RTL and its landing), then ``square.yaml`` and ``splines.yaml`` from mission/examples/missions.
"""

from __future__ import annotations

import argparse
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from mission.formats import load_mission  # noqa: E402
from quadsitl.commander.offboard import OffboardTarget  # noqa: E402
from quadsitl.commander.state import MissionState, Mode  # noqa: E402
from quadsitl.runtime.daemon import Daemon, DaemonConfig  # noqa: E402

MISSIONS = ROOT / "mission" / "examples" / "missions"


def _vehicle(pid: bool) -> Daemon:
    d = Daemon(DaemonConfig(speed=None, instance=58, boot_targets=((), ())))
    if pid:
        d.params.set("QS_CTRL", 0)
        d.params.set("QS_CTRL_GND", 0)
    return d


def _run(d: Daemon, seconds: float, until=None) -> None:
    es, c = d.es, d.commander
    end = es.t_us + round(seconds * 1e6)
    while es.t_us < end and not (until and until()):
        es.run_until(es.t_us + 20_000)
        d.link.tick(es.t_us)
        c.on_gcs_heartbeat(es.t_us)


def moves(pid: bool, quick: bool) -> tuple[float, float]:
    """(CPU s, simulated s): take-off, goto, offboard, RTL and landing (quick: take-off, goto)."""
    d = _vehicle(pid)
    es, c = d.es, d.commander
    t0, s0 = time.process_time(), es.t_us
    _run(d, 3.0)
    c.arm(es.t_us)
    c.takeoff(es.t_us, 4.0)
    _run(d, 12.0)
    c.reposition(es.t_us, (4.0, 2.0, -4.0), None, None)
    _run(d, 3.0 if quick else 7.0)
    if not quick:
        target = OffboardTarget(pos_ned_m=(4.0, -1.0, -5.0), yaw_rad=0.0)
        es.add_observer(20_000, lambda e: c.on_offboard_target(e.t_us, target))
        c.on_offboard_target(es.t_us, target)
        c.set_mode(Mode.OFFBOARD, es.t_us)
        _run(d, 7.0)
        d.params.set("RTL_RETURN_ALT", 6.0)
        c.set_mode(Mode.RTL, es.t_us)
        _run(d, 40.0, lambda: not c.armed)
    return time.process_time() - t0, (es.t_us - s0) * 1e-6


def mission(pid: bool, name: str) -> tuple[float, float]:
    """(CPU s, simulated s) of a mission file from arming to the disarm after it lands."""
    d = _vehicle(pid)
    es, c = d.es, d.commander
    c.set_mission(load_mission(MISSIONS / name).items, 0)
    t0, s0 = time.process_time(), es.t_us
    _run(d, 3.0)
    c.arm(es.t_us)
    c.start_mission(es.t_us)
    _run(d, 120.0, lambda: c.mission_state is MissionState.COMPLETE and not c.armed)
    return time.process_time() - t0, (es.t_us - s0) * 1e-6


def main() -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="one short flight, one run")
    ap.add_argument("--repeat", type=int, default=2, help="runs per flight and controller (the best is printed)")
    args = ap.parse_args()
    repeat = 1 if args.quick else max(1, args.repeat)
    moves(False, True)  # warm-up: every kernel compiled (or loaded from the cache) first
    flights = [("commander moves", lambda pid: moves(pid, args.quick))]
    if not args.quick:
        flights += [(name, lambda pid, n=name: mission(pid, n)) for name in ("square.yaml", "splines.yaml")]
    for label, fly in flights:
        ms = []
        for pid in (True, False):
            cpu, sim = min((fly(pid) for _ in range(repeat)), key=lambda r: r[0])
            ms.append(1e3 * cpu / sim)
        print(f"{label}: pid (QS_CTRL 0) {ms[0]:.1f} ms CPU per simulated s, defaults (paper) {ms[1]:.1f} ms, "
              f"ratio {ms[1] / ms[0]:.2f}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
