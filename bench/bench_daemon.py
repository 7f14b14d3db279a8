"""Daemon figures: real-time factor at --speed max, deadline misses when paced, mission upload.

The daemon runs as its own process (``quadsitl up``, all telemetry streams on at their
defaults); a pymavlink client arms it, takes off and, while it hovers, uploads a
500-item mission. Printed:

- real-time factor while hovering (simulated s / wall s, from the telemetry's time_boot_ms),
- the daemon's own summary on SIGTERM: deadline misses of the paced loop
  (``runtime.clock.Pacer``, 5 ms tolerance; none are possible at ``max``), link counters,
- wall time to upload 500 items (MISSION_COUNT → final MISSION_ACK),

at ``--speed max``, ``--speed N`` and ``--speed 1``.

    python bench/bench_daemon.py [--speed-paced 5] [--seconds 10] [--instance 29]
"""

from __future__ import annotations

import argparse
import math
import os
import signal
import subprocess
import sys
import time

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

ML = mavutil.mavlink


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


def upload(m, n: int) -> float:
    lat0, lon0 = 47.397742, 8.545594
    items = [dict(seq=i, frame=ML.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command=ML.MAV_CMD_NAV_WAYPOINT,
                  current=int(i == 0), autocontinue=1, param1=0.0, param2=1.0, param3=0.0, param4=math.nan,
                  x=int((lat0 + 1e-5 * (i % 50)) * 1e7), y=int((lon0 + 1e-5 * (i // 50)) * 1e7), z=10.0,
                  mission_type=0) for i in range(n)]
    t0 = time.perf_counter()
    m.mav.mission_count_send(m.target_system, 1, n, 0)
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


def fly_and_measure(speed: str, seconds: float, instance: int, n_items: int) -> dict:
    """Run ``quadsitl up --speed SPEED`` as its own process (no GIL shared with the client)."""
    cmd = [sys.executable, "-m", "quadsitl.cli", "up", "--instance", str(instance), "--speed", speed,
           "--no-boot-targets", "--log-level", "WARNING"]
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
        while m.recv_match(blocking=False) is not None:
            pass  # start the window on fresh messages
        first = last = None
        alt = math.nan
        received = 0
        t0 = time.perf_counter()
        t_end = time.monotonic() + seconds
        while time.monotonic() < t_end:  # keep reading: telemetry is consumed, as by a GCS
            m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            while (msg := m.recv_match(blocking=False)) is not None:
                received += 1
                if msg.get_type() == "LOCAL_POSITION_NED":
                    alt = -msg.z
                if msg.get_type() == "ATTITUDE":
                    if first is None:
                        first = (msg.time_boot_ms, time.perf_counter())
                    last = (msg.time_boot_ms, time.perf_counter())
            time.sleep(0.02)
        wall = time.perf_counter() - t0
        up_s = upload(m, n_items)
    finally:
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=20)
    summary = [ln for ln in out.splitlines() if ln.startswith("stopped at")]
    return {
        "rtf": (last[0] - first[0]) * 1e-3 / (last[1] - first[1]),
        "msgs_per_wall_s": received / wall,
        "upload_s": up_s,
        "alt_m": alt,
        "summary": summary[-1] if summary else out[-500:],
    }


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--speed-paced", type=float, default=5.0)
    ap.add_argument("--seconds", type=float, default=10.0)
    ap.add_argument("--instance", type=int, default=29)
    ap.add_argument("--items", type=int, default=500)
    a = ap.parse_args()
    for speed in ("max", f"{a.speed_paced:g}", "1"):
        r = fly_and_measure(speed, a.seconds, a.instance, a.items)
        print(f"--speed {speed}, hovering at {r['alt_m']:.1f} m, telemetry on: real-time factor {r['rtf']:.2f} "
              f"(from time_boot_ms), {r['msgs_per_wall_s']:.0f} messages/s to the client, "
              f"{a.items}-item mission upload {r['upload_s']:.2f} s")
        print(f"  daemon: {r['summary']}")


if __name__ == "__main__":
    main()
