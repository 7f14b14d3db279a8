"""Planning's cost, and what it does to the paced loop (issue 17).

    python bench/bench_planning.py [--items 100 500] [--daemon] [--seed 1] [--quick]

1. CPU seconds of ``plan_mission`` for a take-off and N random waypoints in a 100 m square
   (altitudes 5-20 m), on the iris profile with the daemon's default parameters.
2. With ``--daemon``: ``quadsitl up --speed 1`` and a pymavlink client; over a quiet window
   and then over a 500-item upload, its planning and the first 12 s of the mission, the
   largest heartbeat gap and the loop's deadline misses and largest lateness as the vehicle
   reports them (SYS_STATUS errors_count1/2). The quiet window is the machine's own share.

``--quick`` (what the test runs): 20 and 50 waypoints, and for ``--daemon`` a 1.5 s quiet
window (it must hold a heartbeat of the 1 Hz stream for a gap to be measured: a 1 s window
can fall between two), a 50-item upload and 1 s of flight: the same figures on a smaller
mission.
"""

from __future__ import annotations

import argparse
import random
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from firmware_sim.profile import load_vehicle_profile  # noqa: E402
from mission.geo import GeoPoint  # noqa: E402
from mission.mavlink_items import Cmd, Frame, MissionItem  # noqa: E402
from quadsitl.guidance.mission import MissionParams, limits_from_model, plan_mission  # noqa: E402
from quadsitl.params import ParamTable  # noqa: E402
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile  # noqa: E402

HOME = GeoPoint(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)


def random_items(n: int, seed: int) -> list[MissionItem]:
    rng = random.Random(seed)
    out = [MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_TAKEOFF, z=10.0)]
    for k in range(n):
        out.append(MissionItem(seq=k + 1, frame=Frame.LOCAL_NED, command=Cmd.NAV_WAYPOINT,
                               x=int(rng.uniform(-50, 50) * 1e4), y=int(rng.uniform(-50, 50) * 1e4),
                               z=-rng.uniform(5.0, 20.0)))
    return out


def planner_cpu(n: int, seed: int) -> None:
    model = vehicle_model_from_profile(load_vehicle_profile("iris"))
    items = random_items(n, seed)
    t0 = time.process_time()
    plan = plan_mission(items, home=HOME, limits=limits_from_model(model),
                        params=MissionParams.from_params(ParamTable().get), start_pos_ned_m=(0.0, 0.0, -10.0))
    cpu = time.process_time() - t0
    print(f"plan_mission, {n} random waypoints: {cpu:.3f} s CPU ({len(plan.pieces)} pieces, "
          f"{plan.duration_s:.0f} s of flight)")


def daemon_run(n_items: int, quiet_s: float, flight_s: float, instance: int) -> None:
    from tests.peers.daemon_proc import DaemonProcess
    from tests.peers.test_planning_off_loop import Watch, _items

    d = DaemonProcess(instance, "1").start()
    try:
        w = Watch.settled(d)
        w.watch(quiet_s)
        print(f"quiet {quiet_s:g} s: heartbeat gap {w.max_gap_s:.2f} s, deadline misses {w.misses}, "
              f"max lateness {w.max_late_ms} ms")
        w.reset()
        t0 = time.monotonic()
        ack = w.upload(_items(n_items))
        t_ack = time.monotonic() - t0
        w.arm_and_start()
        w.watch(flight_s)
        print(f"{n_items}-item upload (ACK {ack} after {t_ack:.2f} s, {w.ack_wait_s:.2f} s of it after the last item), planning, start, {flight_s:g} s of flight: "
              f"heartbeat gap {w.max_gap_s:.2f} s, deadline misses {w.misses}, max lateness {w.max_late_ms} ms")
    finally:
        d.stop()


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--items", type=int, nargs="*", default=None, help="waypoint counts to plan (default 100 500)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--daemon", action="store_true")
    ap.add_argument("--instance", type=int, default=28, help="the daemon's instance (ports 18570+i, 14580+i)")
    ap.add_argument("--quick", action="store_true", help="a small mission and short windows")
    a = ap.parse_args()
    for n in a.items if a.items is not None else ([20, 50] if a.quick else [100, 500]):
        planner_cpu(n, a.seed)
    if a.daemon:
        daemon_run(*((50, 1.5, 1.0) if a.quick else (500, 15.0, 12.0)), a.instance)


if __name__ == "__main__":
    main()
