"""What an attacker on loopback gets out of ``quadsitl up``: amplification, lockout, durability, floods.

The daemon runs as its own process (``--speed 1``, a state directory, no signing key: the
worst case). Printed:

- amplification: bytes sent back to a fresh source for a 1-byte datagram, a 14-byte
  PARAM_REQUEST_LIST without a HEARTBEAT, and (for comparison) after a HEARTBEAT;
- lockout: peer A starts an upload (MISSION_COUNT) and goes silent; peer B asks every 0.25 s;
  the time until B's upload is accepted, and the STATUSTEXT reason B was given meanwhile;
- durability: ``--rounds`` times PARAM_SET → echo → ``kill -9`` at once → restart → read back;
- flood: MISSION_CLEAR_ALL at ``--flood-rate`` per second for ``--flood-s`` seconds: ACKs
  received, the daemon's state writes for those changes and its deadline misses.

    python bench/bench_link_abuse.py [--rounds 6] [--flood-rate 1000] [--flood-s 10] [--instance 28]
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import sys
import tempfile
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))
from tests.peers.daemon_proc import DaemonProcess, bytes_back

ML = mavutil.mavlink


def conn(port: int, sysid: int = 255):
    return mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid, source_component=190,
                                      dialect="common")


def hello(m) -> None:
    for _ in range(40):
        m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if hb is not None and hb.get_srcComponent() == 1:
            m.target_system = hb.get_srcSystem()
            return
    raise RuntimeError("no vehicle")


def amplification(d) -> None:
    enc = conn(d.gcs_port).mav
    req = bytes(enc.param_request_list_encode(d.sysid, 1).pack(enc))
    hb = bytes(enc.heartbeat_encode(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(enc))
    one = bytes_back(d.gcs_port, [b"\x00"])
    unadmitted = bytes_back(d.gcs_port, [req])
    admitted = bytes_back(d.gcs_port, [hb, req], 4.0)
    print(f"amplification: 1-byte datagram -> {one} bytes back; {len(req)}-byte PARAM_REQUEST_LIST without "
          f"HEARTBEAT -> {unadmitted} bytes (x{unadmitted / len(req):.2f}); after a {len(hb)}-byte HEARTBEAT "
          f"-> {admitted} bytes in 4 s (an admitted peer gets the list and telemetry)")


def lockout(d) -> None:
    a, b = conn(d.gcs_port, 250), conn(d.gcs_port, 251)
    hello(a)
    hello(b)
    a.mav.mission_count_send(d.sysid, 1, 5, 0)  # ... and A is never heard of again
    t0 = time.monotonic()
    reasons = set()
    while time.monotonic() - t0 < 30:
        b.mav.mission_count_send(d.sysid, 1, 1, 0)
        end = time.monotonic() + 0.25
        while time.monotonic() < end:
            msg = b.recv_match(blocking=True, timeout=0.05)
            if msg is None:
                continue
            if msg.get_type() == "STATUSTEXT" and "refused" in msg.text:
                reasons.add(msg.text)
            if msg.get_type() == "MISSION_REQUEST_INT" and msg.target_system == 251:
                print(f"lockout: B's upload accepted {time.monotonic() - t0:.2f} s after A went silent; "
                      f"meanwhile: {sorted(reasons)[:2]}")
                b.mav.mission_ack_send(d.sysid, 1, ML.MAV_MISSION_OPERATION_CANCELLED, 0)
                return
            if msg.get_type() == "HEARTBEAT":
                b.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    print("lockout: B still refused after 30 s")


def durability(d, rounds: int) -> None:
    kept = 0
    for i in range(rounds):
        m = conn(d.api_port)
        hello(m)
        value = 2.0 + 0.125 * i
        m.mav.param_set_send(d.sysid, 1, b"MPC_XY_CRUISE", value, ML.MAV_PARAM_TYPE_REAL32)
        t0 = time.monotonic()
        while time.monotonic() - t0 < 5:
            p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.1)
            if p is not None and p.param_id == "MPC_XY_CRUISE" and abs(p.param_value - value) < 1e-6:
                break
        echo_s = time.monotonic() - t0
        d.stop(sig=signal.SIGKILL)
        d.start()
        m = conn(d.api_port)
        hello(m)
        m.mav.param_request_read_send(d.sysid, 1, b"MPC_XY_CRUISE", -1)
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=3)
        ok = p is not None and abs(p.param_value - value) < 1e-6
        kept += ok
        print(f"  round {i + 1}: echo after {echo_s * 1e3:.0f} ms, kill -9 at once, after restart {'kept' if ok else 'LOST'}")
    print(f"durability: {kept} of {rounds} acknowledged parameter values kept across kill -9")


def flood(d, rate: float, seconds: float) -> None:
    m = conn(d.gcs_port)
    hello(m)
    acks = sent = 0
    t0 = time.monotonic()
    next_hb = t0
    while time.monotonic() - t0 < seconds:
        m.mav.mission_clear_all_send(d.sysid, 1, 0)
        sent += 1
        while (msg := m.recv_match(blocking=False)) is not None:
            acks += msg.get_type() == "MISSION_ACK"
        if time.monotonic() >= next_hb:
            m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            next_hb += 1.0
        ahead = t0 + sent / rate - time.monotonic()
        if ahead > 0:
            time.sleep(ahead)
    end = time.monotonic() + 2.0
    while time.monotonic() < end:
        msg = m.recv_match(blocking=True, timeout=0.1)
        acks += msg is not None and msg.get_type() == "MISSION_ACK"
    d.stop()
    summary = next((ln for ln in d.output if ln.startswith("stopped at")), "")
    writes = re.search(r"state writes (\d+) for (\d+) changes", summary)
    misses = re.search(r"deadline misses (\d+) \(max lateness ([\d.]+) ms\)", summary)
    print(f"flood: {sent} MISSION_CLEAR_ALL in {seconds:g} s -> {acks} MISSION_ACKs, "
          f"{writes.group(1) if writes else '?'} state writes for {writes.group(2) if writes else '?'} changes, "
          f"deadline misses {misses.group(1) if misses else '?'} (max lateness {misses.group(2) if misses else '?'} ms)")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--rounds", type=int, default=6)
    ap.add_argument("--flood-rate", type=float, default=1000.0)
    ap.add_argument("--flood-s", type=float, default=10.0)
    ap.add_argument("--instance", type=int, default=28)
    args = ap.parse_args()
    with tempfile.TemporaryDirectory(prefix="qs-abuse-") as tmp:
        d = DaemonProcess(args.instance, "1", state_dir=Path(tmp) / "state").start()
        try:
            amplification(d)
            lockout(d)
            durability(d, args.rounds)
            flood(d, args.flood_rate, args.flood_s)
        finally:
            d.stop()


if __name__ == "__main__":
    main()
