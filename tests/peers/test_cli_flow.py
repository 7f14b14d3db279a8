"""The README's mission flow, run as written (issue 17): ``quadsitl up &``, ``quadsitl mission
upload FILE``, ``quadsitl mission start``. ``start`` stays, printing each item reached and the
progress, keeping the link alive with its heartbeats, until the mission is complete — so the
vehicle never declares the data link lost (it did ~10 s after a one-shot ``start`` left).
"""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

from mission.formats import load_mission

from .daemon_proc import DaemonProcess

MISSION = Path(__file__).resolve().parents[2] / "mission" / "examples" / "missions" / "tfl-paper.yaml"


def _cli(*args: str, timeout_s: float) -> subprocess.CompletedProcess:
    return subprocess.run([sys.executable, "-m", "quadsitl.cli", *args], capture_output=True, text=True, check=False,
                          timeout=timeout_s)


def test_upload_then_start_stays_until_the_mission_is_complete():
    with DaemonProcess(26, speed="8") as d:
        to = f"127.0.0.1:{d.api_port}"
        up = _cli("mission", "upload", str(MISSION), "--to", to, timeout_s=60)
        assert up.returncode == 0, up.stdout + up.stderr
        start = _cli("mission", "start", "--to", to, timeout_s=240)
        out = start.stdout
        assert start.returncode == 0, out + start.stderr
        assert "armed" in out and "mission started" in out
        n = len(load_mission(MISSION).items)
        reached = {int(line.split()[1]) for line in out.splitlines() if line.startswith("item ") and line.endswith(" reached")}
        # progress is the vehicle's: the paper's speed profile turns back before the knots of
        # items 14-18, which are never passed, never reported; item 13 is passed only just
        # (test_mission_e2e says why)
        assert set(range(13)) | {n - 1} <= reached and not reached & set(range(14, n - 1)), out
        assert "mission complete" in out, out
        progress = [line for line in out.splitlines() if ", mode " in line]
        assert any("mode mission" in line for line in progress), out  # the once-a-second progress lines
    assert not any("Data link lost" in line for line in d.output), "".join(d.output)
