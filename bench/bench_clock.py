"""Real time at --speed 1: the vehicle's clock (time_boot_ms) as a client sees it, against its own.

``quadsitl up --speed 1`` runs as its own process; a pymavlink client arms it, takes off and,
while it hovers, stamps every ATTITUDE (20 Hz) with its own monotonic clock on receipt for
``--seconds``. The offset (client clock − time_boot_ms) holds the link's latency, which is
constant but for jitter; printed:

- the change of the offset from its median: p50 / p99 / max of |offset − median| in ms,
- drift: the slope of a least-squares line through the offsets (ms per minute, and ppm), and
  the offset's change from the first to the last 10 s of the window (ms),
- the daemon's own summary on SIGTERM (deadline misses of the paced loop).

Target (issue 14): within 2 ms p99, no drift.

    python bench/bench_clock.py [--seconds 60] [--settle 8] [--instance 31]

``--settle`` is the wait after the take-off before measuring (climbed and hovering); the
test's short form cuts it, as it cuts ``--seconds``: it only shows the script runs.
"""

from __future__ import annotations

import argparse
import signal
import statistics
import subprocess
import sys
import time

from bench_daemon import ML, client, command


def percentile(xs: list[float], q: float) -> float:
    s = sorted(xs)
    return s[min(len(s) - 1, int(round(q * (len(s) - 1))))]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--seconds", type=float, default=60.0)
    ap.add_argument("--settle", type=float, default=8.0, help="wall seconds after the take-off before measuring")
    ap.add_argument("--instance", type=int, default=31)
    a = ap.parse_args()
    cmd = [sys.executable, "-m", "quadsitl.cli", "up", "--instance", str(a.instance), "--speed", "1",
           "--no-boot-targets", "--log-level", "WARNING"]
    proc = subprocess.Popen(cmd, stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    samples: list[tuple[float, float]] = []  # (client s, vehicle s)
    try:
        while True:
            line = proc.stdout.readline()
            if not line or line.strip() == "ready":
                break
        m = client(18570 + a.instance)
        assert command(m, ML.MAV_CMD_COMPONENT_ARM_DISARM, 1.0) == ML.MAV_RESULT_ACCEPTED
        assert command(m, ML.MAV_CMD_NAV_TAKEOFF) == ML.MAV_RESULT_ACCEPTED
        time.sleep(a.settle)  # by default climbed and hovering
        while m.recv_match(blocking=False) is not None:
            pass
        t_end = time.monotonic() + a.seconds
        next_hb = 0.0
        while (now := time.monotonic()) < t_end:
            if now >= next_hb:
                m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                next_hb = now + 1.0
            msg = m.recv_match(type="ATTITUDE", blocking=True, timeout=0.1)
            if msg is not None:
                samples.append((time.monotonic(), msg.time_boot_ms * 1e-3))
    finally:
        proc.send_signal(signal.SIGTERM)
        out, _ = proc.communicate(timeout=60)
    t0 = samples[0][0]
    xs = [c - t0 for c, _ in samples]
    offs_ms = [(c - v) * 1e3 for c, v in samples]
    med = statistics.median(offs_ms)
    dev = [abs(o - med) for o in offs_ms]
    slope, _ = statistics.linear_regression(xs, offs_ms)  # ms per client s
    head = [o for x, o in zip(xs, offs_ms, strict=True) if x < 10.0]
    tail = [o for x, o in zip(xs, offs_ms, strict=True) if x > xs[-1] - 10.0]
    print(f"--speed 1, from {a.settle:g} s after the take-off, {len(samples)} ATTITUDE over {xs[-1]:.1f} s of the "
          "client's clock:")
    print(f"  offset change from its median: p50 {percentile(dev, 0.5):.2f} ms, p99 {percentile(dev, 0.99):.2f} ms, "
          f"max {max(dev):.2f} ms")
    print(f"  drift: {slope * 60:.3f} ms per minute ({slope * 1e3:.1f} ppm); median offset last 10 s − first 10 s: "
          f"{statistics.median(tail) - statistics.median(head):.2f} ms")
    summary = [ln for ln in out.splitlines() if ln.startswith("stopped at")]
    print(f"  daemon: {summary[-1] if summary else out[-500:]}")


if __name__ == "__main__":
    main()
