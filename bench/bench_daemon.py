"""Daemon figures: real-time factor at --speed max hovering and flying a mission, telemetry on.

The daemon runs as its own process (``quadsitl up``, all telemetry streams on at their
defaults); a pymavlink client arms it, takes off and, while it hovers, measures; then it
uploads a waypoint mission (a few laps of a square), starts it and measures again while the
mission flies; last it uploads a 500-item mission and times the upload. Printed per speed:

- real-time factor hovering and flying the mission: simulated s (from the telemetry's
  time_boot_ms) per wall s, and per CPU s of the daemon process (``/proc/PID/stat``, Linux):
  on a machine other jobs load, the CPU figure is the one that says what the code costs;
- messages per wall second reaching the client, and per simulated second (the stream rates
  are in simulated time: the second figure must not change with the speed);
- the daemon's own summary on SIGTERM: deadline misses of the paced loop
  (``runtime.clock.Pacer``, 5 ms tolerance; none are possible at ``max``), link counters,
- wall time to upload 500 items (MISSION_COUNT → final MISSION_ACK).

``--profile FILE`` runs the daemon (the first speed only) under cProfile, writes the profile
to FILE and prints its top functions by own time.

    python bench/bench_daemon.py [--speeds max,5,1] [--seconds 10] [--instance 29] [--profile F]
"""

from __future__ import annotations

import argparse
import math
import os
import pstats
import signal
import subprocess
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

ML = mavutil.mavlink
LAT0, LON0 = 47.397742, 8.545594  # the daemon's default --home
PX4_SUB_MISSION = 4  # custom_mode >> 24 in AUTO (quadsitl.link.convert)


def client(port: int):
    m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190, dialect="common")
    for _ in range(50):
        m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if hb is not None:
            m.target_system = hb.get_srcSystem()
            return m
    raise RuntimeError("no heartbeat")


def command(m, cmd: int, *p: float) -> int:
    ps = list(p) + [math.nan] * (7 - len(p))
    for _ in range(10):
        m.mav.command_long_send(m.target_system, 1, cmd, 0, *ps)
        t_end = time.monotonic() + 1.0
        while time.monotonic() < t_end:
            a = m.recv_match(type="COMMAND_ACK", blocking=True, timeout=0.2)
            if a is not None and a.command == cmd:
                return a.result
    raise RuntimeError(f"no ack for {cmd}")


def waypoint(i: int, north_m: float, east_m: float, alt_m: float) -> dict:
    lat = LAT0 + north_m / 111_195.0
    lon = LON0 + east_m / (111_195.0 * math.cos(math.radians(LAT0)))
    return dict(seq=i, frame=ML.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command=ML.MAV_CMD_NAV_WAYPOINT,
                current=int(i == 0), autocontinue=1, param1=0.0, param2=1.0, param3=0.0, param4=math.nan,
                x=int(round(lat * 1e7)), y=int(round(lon * 1e7)), z=alt_m, mission_type=0)


def grid_items(n: int) -> list[dict]:
    """``n`` waypoints 1.1 m apart in rows of 50 (the large upload)."""
    return [waypoint(i, 1.112 * (i % 50), 1.112 * (i // 50), 10.0) for i in range(n)]


def square_items(laps: int, side_m: float = 30.0, alt_m: float = 10.0) -> list[dict]:
    """``laps`` laps of a square (the mission flown while measuring)."""
    corners = ((side_m, 0.0), (side_m, side_m), (0.0, side_m), (0.0, 0.0))
    return [waypoint(i, *corners[i % 4], alt_m) for i in range(4 * laps)]


def upload(m, items: list[dict]) -> float:
    t0 = time.perf_counter()
    m.mav.mission_count_send(m.target_system, 1, len(items), 0)
    while time.perf_counter() - t0 < 120:
        msg = m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_ACK"], blocking=True, timeout=1.0)
        if msg is None or msg.target_system != 255:
            continue
        if msg.get_type() == "MISSION_ACK":
            if msg.type != 0:
                raise RuntimeError(f"upload refused: {msg.type}")
            return time.perf_counter() - t0
        m.mav.mission_item_int_send(m.target_system, 1, **items[msg.seq])
    raise RuntimeError("upload timed out")


def cpu_s(pid: int) -> float:
    """User + system CPU time of process ``pid`` so far (Linux ``/proc``)."""
    with open(f"/proc/{pid}/stat") as f:
        fields = f.read().rsplit(")", 1)[1].split()
    return (int(fields[11]) + int(fields[12])) / os.sysconf("SC_CLK_TCK")


def measure(m, pid: int, seconds: float, *, until_mission_ends: bool = False) -> dict:
    """Read telemetry for ``seconds`` of wall time (or until the mission is over): simulated
    time per wall second and per CPU second of the daemon, messages per wall and simulated s."""
    while m.recv_match(blocking=False) is not None:
        pass  # start the window on fresh messages
    first = last = None
    alt = math.nan
    received = 0
    in_mission = False
    t_end = time.monotonic() + seconds
    next_hb = 0.0
    while time.monotonic() < t_end:  # keep reading: telemetry is consumed, as by a GCS
        if time.monotonic() >= next_hb:  # a GCS's heartbeat, 1 Hz of wall time
            m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            next_hb = time.monotonic() + 1.0
        ended = False
        while (msg := m.recv_match(blocking=False)) is not None:
            kind = msg.get_type()
            if first is not None:
                received += 1
            if kind == "LOCAL_POSITION_NED":
                alt = -msg.z
            elif kind == "HEARTBEAT" and msg.get_srcSystem() == m.target_system:
                mission_now = (msg.custom_mode >> 24) == PX4_SUB_MISSION
                ended = until_mission_ends and in_mission and not mission_now
                in_mission = in_mission or mission_now
            elif kind == "ATTITUDE":
                now = (msg.time_boot_ms, time.perf_counter(), cpu_s(pid))
                if first is None:
                    first = now
                last = now
        if ended:
            break
        time.sleep(0.01)
    if first is None or last is None or last[0] == first[0]:
        raise RuntimeError("no telemetry in the window")
    sim_s = (last[0] - first[0]) * 1e-3
    return {
        "rtf": sim_s / (last[1] - first[1]),
        "rtf_cpu": sim_s / max(last[2] - first[2], 1e-9),
        "sim_s": sim_s,
        "msgs_per_wall_s": received / (last[1] - first[1]),
        "msgs_per_sim_s": received / sim_s,
        "alt_m": alt,
    }


def fly_and_measure(speed: str, seconds: float, instance: int, n_items: int, laps: int,
                    profile: str | None = None) -> dict:
    """Run ``quadsitl up --speed SPEED`` as its own process (no GIL shared with the client)."""
    cmd = [sys.executable, "-m", "quadsitl.cli", "up", "--instance", str(instance), "--speed", speed,
           "--no-boot-targets", "--log-level", "WARNING"]
    if profile:
        # through -c, not -m cProfile: the planner's spawned worker must not re-run __main__
        cmd[1:3] = ["-c", f"import cProfile, sys; from quadsitl.cli import main; "
                          f"cProfile.run('main(sys.argv[1:])', {profile!r})"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        while True:
            line = proc.stdout.readline()
            if not line or line.strip() == "ready":
                break
        m = client(18570 + instance)
        time.sleep(0.5)
        assert command(m, ML.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) == ML.MAV_RESULT_ACCEPTED
        assert command(m, ML.MAV_CMD_NAV_TAKEOFF) == ML.MAV_RESULT_ACCEPTED
        time.sleep(1.0)
        hover = measure(m, proc.pid, seconds)
        upload(m, square_items(laps))
        assert command(m, ML.MAV_CMD_MISSION_START, 0, 0) == ML.MAV_RESULT_ACCEPTED
        mission = measure(m, proc.pid, seconds, until_mission_ends=True)
        up_s = upload(m, grid_items(n_items))
    finally:
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=60)
    summary = [ln for ln in out.splitlines() if ln.startswith("stopped at")]
    return {"hover": hover, "mission": mission, "upload_s": up_s,
            "summary": summary[-1] if summary else out[-500:]}


def line(label: str, r: dict) -> str:
    return (f"  {label}: real-time factor {r['rtf']:.1f} wall, {r['rtf_cpu']:.1f} CPU "
            f"(over {r['sim_s']:.0f} s simulated), {r['msgs_per_wall_s']:.0f} messages/wall s, "
            f"{r['msgs_per_sim_s']:.1f} messages/simulated s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--speeds", default="max,5,1", help="comma-separated --speed values to run")
    ap.add_argument("--seconds", type=float, default=10.0, help="wall seconds per measuring window")
    ap.add_argument("--instance", type=int, default=29)
    ap.add_argument("--items", type=int, default=500)
    ap.add_argument("--laps", type=int, default=12, help="laps of the 30 m square flown while measuring")
    ap.add_argument("--profile", metavar="FILE", help="cProfile the daemon at the first speed, into FILE")
    ap.add_argument("--top", type=int, default=25, help="functions of the profile printed")
    a = ap.parse_args()
    for k, speed in enumerate(a.speeds.split(",")):
        prof = a.profile if k == 0 else None
        r = fly_and_measure(speed, a.seconds, a.instance, a.items, a.laps, prof)
        print(f"--speed {speed}, telemetry on{' (under cProfile)' if prof else ''}:")
        print(line(f"hovering at {r['hover']['alt_m']:.1f} m", r["hover"]))
        print(line(f"flying {4 * a.laps} waypoints", r["mission"]))
        print(f"  {a.items}-item mission upload {r['upload_s']:.2f} s")
        print(f"  daemon: {r['summary']}", flush=True)
        if prof:
            pstats.Stats(prof).sort_stats("tottime").print_stats(a.top)


if __name__ == "__main__":
    main()
