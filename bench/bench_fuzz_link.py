"""Fuzz ``quadsitl up`` over loopback UDP and print what it cost the vehicle.

The daemon runs as its own process (``--speed 1``, a state directory, by default a signing
key); ``quadsitl.link.fuzz.FrameFuzzer`` datagrams (valid-CRC frames over the whole common
dialect, malformed and oversized ones) go to both ports from 40 source addresses (more than
the peer table holds) at ``--rate`` per second, while a monitor (a GCS client, signed when the
daemon has a key; without one, the fuzzing sources may push it out of the peer table) watches
the vehicle's heartbeats. Printed:

- crashes: the daemon still running, and tracebacks in its output,
- heartbeat gaps seen by the monitor (wall clock; 1 Hz is a gap of 1 s),
- the daemon's own loop lateness (deadline misses and max lateness at SIGTERM) and link counters,
- RSS of the daemon before and after,
- every state change: parameters (full list before/after), mission count, armed flag and mode
  (each heartbeat), STATUSTEXTs the vehicle sent.

    python bench/bench_fuzz_link.py [--count 1000000] [--rate 5000] [--seed 1] [--no-signing]

``tests/peers/test_fuzz_daemon.py`` runs this command with ``--count 10000``. Exit code 1 if
the daemon crashed.
"""

from __future__ import annotations

import argparse
import os
import re
import signal
import socket
import subprocess
import sys
import tempfile
import threading
import time
from pathlib import Path

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

from quadsitl.link.fuzz import FrameFuzzer
from quadsitl.link.signing import load_key, new_key_file

ML = mavutil.mavlink
SOURCES = 40


def _rss_kb(pid: int) -> int:
    for line in Path(f"/proc/{pid}/status").read_text().splitlines():
        if line.startswith("VmRSS:"):
            return int(line.split()[1])
    return -1


class Monitor:
    """A plain GCS client in a thread: heartbeats out at 1 Hz, the vehicle's heartbeats timed."""

    def __init__(self, port: int, key: bytes | None) -> None:
        self.m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190,
                                            dialect="common")
        if key is not None:  # a signed ground station: the peer table keeps it however many sources come
            self.m.setup_signing(key, sign_outgoing=True)
        self.last_hb: float | None = None
        self.max_gap_s = 0.0
        self.heartbeats = 0
        self.changes: list[str] = []
        self.statustexts: list[str] = []
        self._state: tuple | None = None
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)

    def hello(self, timeout_s: float = 10.0) -> None:
        end = time.monotonic() + timeout_s
        while time.monotonic() < end:
            self.m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            hb = self.m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
            if hb is not None and hb.get_srcComponent() == 1:
                self.m.target_system = hb.get_srcSystem()
                return
        raise RuntimeError("no heartbeat from the vehicle")

    def snapshot(self) -> tuple[dict[str, float], int]:
        """Every parameter and the mission count, read over the link."""
        m = self.m
        params: dict[str, float] = {}
        total = None
        for _attempt in range(3):
            m.mav.param_request_list_send(m.target_system, 1)
            end = time.monotonic() + 5.0
            while time.monotonic() < end and (total is None or len(params) < total):
                p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.2)
                if p is not None:
                    params[p.param_id] = p.param_value
                    total = p.param_count
            if total is not None and len(params) >= total:
                break
        count = -1
        for _attempt in range(5):
            m.mav.mission_request_list_send(m.target_system, 1, 0)
            c = m.recv_match(type="MISSION_COUNT", blocking=True, timeout=1.0)
            if c is not None and c.target_system == 255:
                count = c.count
                break
        return params, count

    def _run(self) -> None:
        m = self.m
        next_hb = 0.0
        while not self._stop.is_set():
            now = time.monotonic()
            if now >= next_hb:
                m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                next_hb = now + 1.0
            msg = m.recv_match(blocking=True, timeout=0.1)
            if msg is None or msg.get_srcComponent() != 1:
                continue
            kind = msg.get_type()
            if kind == "HEARTBEAT":
                t = time.monotonic()
                if self.last_hb is not None:
                    self.max_gap_s = max(self.max_gap_s, t - self.last_hb)
                self.last_hb = t
                self.heartbeats += 1
                state = (bool(msg.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED), msg.custom_mode, msg.system_status)
                if self._state is not None and state != self._state:
                    self.changes.append(f"armed/custom_mode/status {self._state} -> {state}")
                self._state = state
            elif kind == "STATUSTEXT":
                self.statustexts.append(msg.text)

    def start(self) -> None:
        self._thread.start()

    def stop(self) -> None:
        self._stop.set()
        self._thread.join(3.0)


def run(count: int, *, seed: int = 1, rate: float = 5000.0, instance: int = 29, signing: bool = True,
        out=print) -> dict:
    with tempfile.TemporaryDirectory(prefix="qs-fuzz-") as tmp:
        tmp_path = Path(tmp)
        cmd = [sys.executable, "-m", "quadsitl.cli", "up", "--instance", str(instance), "--speed", "1",
               "--no-boot-targets", "--state-dir", str(tmp_path / "state"), "--log-level", "WARNING"]
        if signing:
            new_key_file(tmp_path / "key.hex")
            cmd += ["--signing-key", str(tmp_path / "key.hex")]
        log_path = tmp_path / "daemon.log"
        with open(log_path, "w") as log:
            proc = subprocess.Popen(cmd, stdout=log, stderr=subprocess.STDOUT, env=dict(os.environ, PYTHONUNBUFFERED="1"))
        try:
            end = time.monotonic() + 60
            while "ready" not in log_path.read_text() and time.monotonic() < end and proc.poll() is None:
                time.sleep(0.1)
            gcs_port, api_port = 18570 + instance, 14580 + instance
            mon = Monitor(gcs_port, load_key(tmp_path / "key.hex") if signing else None)
            mon.hello()
            params_before, mission_before = mon.snapshot()
            rss_before = _rss_kb(proc.pid)
            mon.start()
            socks = []
            for _ in range(SOURCES):
                s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
                s.bind(("127.0.0.1", 0))
                socks.append(s)
            fuzz = FrameFuzzer(seed, target_system=1 + instance)
            t0 = time.monotonic()
            kinds: dict[str, int] = {}
            for i in range(count):
                kind, data = fuzz.datagram()
                kinds[kind] = kinds.get(kind, 0) + 1
                try:
                    socks[i % SOURCES].sendto(data, ("127.0.0.1", gcs_port if i % 3 else api_port))
                except OSError:
                    pass  # larger than a UDP datagram can be
                if i % 200 == 199:
                    ahead = t0 + (i + 1) / rate - time.monotonic()
                    if ahead > 0:
                        time.sleep(ahead)
                if i % 100_000 == 99_999:
                    out(f"  {i + 1} sent, {time.monotonic() - t0:.0f} s, heartbeat gap so far {mon.max_gap_s:.2f} s")
            sent_s = time.monotonic() - t0
            for s in socks:
                s.close()
            time.sleep(2.0)
            mon.stop()
            alive = proc.poll() is None
            rss_after = _rss_kb(proc.pid) if alive else -1
            params_after, mission_after = mon.snapshot() if alive else ({}, -1)
        finally:
            if proc.poll() is None:
                proc.send_signal(signal.SIGTERM)
                try:
                    proc.wait(20)
                except subprocess.TimeoutExpired:
                    proc.kill()
                    proc.wait(5)
        text = log_path.read_text()
    changed = sorted(k for k in set(params_before) | set(params_after) if params_before.get(k) != params_after.get(k))
    stop_line = next((ln for ln in text.splitlines() if ln.startswith("stopped at")), "")
    misses = re.search(r"deadline misses (\d+) \(max lateness ([\d.]+) ms\)", stop_line)
    report = {
        "count": count, "sent_s": sent_s, "kinds": kinds, "alive": alive, "returncode": proc.returncode,
        "tracebacks": text.count("Traceback"), "max_heartbeat_gap_s": mon.max_gap_s, "heartbeats": mon.heartbeats,
        "deadline_misses": int(misses.group(1)) if misses else None,
        "max_lateness_ms": float(misses.group(2)) if misses else None,
        "rss_before_kb": rss_before, "rss_after_kb": rss_after,
        "params_changed": changed, "param_count": (len(params_before), len(params_after)),
        "mission_count": (mission_before, mission_after), "mode_changes": mon.changes,
        "statustexts": len(mon.statustexts), "daemon_summary": stop_line, "signing": signing,
    }
    crashes = int(not alive or proc.returncode not in (0, None)) + report["tracebacks"]
    report["crashes"] = crashes
    out(f"fuzzed {count} datagrams in {sent_s:.1f} s ({count / max(sent_s, 1e-9):.0f}/s), signing {'on' if signing else 'off'}, "
        f"kinds {kinds}")
    out(f"crashes {crashes} (alive at the end: {alive}, exit code {proc.returncode}, tracebacks {report['tracebacks']})")
    out(f"heartbeats {mon.heartbeats}, max heartbeat gap {mon.max_gap_s:.2f} s")
    out(f"loop: deadline misses {report['deadline_misses']}, max lateness {report['max_lateness_ms']} ms")
    out(f"RSS {rss_before / 1024:.1f} MiB before, {rss_after / 1024:.1f} MiB after")
    out(f"state changes: params {changed or 'none'} ({len(params_before)} read before, {len(params_after)} after), "
        f"mission count {mission_before} -> {mission_after}, armed/mode {mon.changes or 'none'}, "
        f"STATUSTEXTs {len(mon.statustexts)}")
    out(f"daemon: {stop_line}")
    return report


def main(argv: list[str] | None = None) -> dict:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--count", type=int, default=1_000_000)
    ap.add_argument("--rate", type=float, default=5000.0, help="datagrams per second (default 5000)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--instance", type=int, default=29)
    ap.add_argument("--no-signing", action="store_true", help="run the daemon without a signing key")
    args = ap.parse_args(argv)
    return run(args.count, seed=args.seed, rate=args.rate, instance=args.instance, signing=not args.no_signing)


if __name__ == "__main__":
    raise SystemExit(1 if main()["crashes"] else 0)
