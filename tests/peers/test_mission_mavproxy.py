"""MAVProxy ``wp load`` of a QGC WPL 110 file written by ``quadsitl mission convert`` (instance 45).

MAVProxy sends MISSION_COUNT once and answers requests with MISSION_ITEM_INT holding
``int(deg·1e7)`` (truncated) of the file's digits; the mission our client downloads back must
be exactly the one in the file.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from mission.formats import load_mission
from quadsitl.cli import main

from .daemon_proc import DaemonProcess

pytestmark = pytest.mark.peer
import pexpect  # noqa: E402 - the test extra installs it: a missing client fails

EXAMPLES = Path(__file__).resolve().parents[2] / "mission" / "examples" / "missions"
MAVPROXY = Path(sys.executable).with_name("mavproxy.py")


def test_mavproxy_wp_load_uploads_our_wpl_file_exactly(tmp_path):
    assert MAVPROXY.exists(), f"MAVProxy not installed beside {sys.executable} (the test extra installs it)"
    wpl = tmp_path / "square.waypoints"
    assert main(["mission", "convert", str(EXAMPLES / "square.yaml"), str(wpl), "--global"]) == 0
    with DaemonProcess(45, speed="1") as d:
        child = pexpect.spawn(str(MAVPROXY), [f"--master=udpout:127.0.0.1:{d.gcs_port}", "--no-state"],
                              encoding="utf-8", timeout=30, cwd=str(tmp_path))
        try:
            child.expect("Detected vehicle", timeout=30)
            child.sendline(f"wp load {wpl}")
            child.expect(r"Got MISSION_ACK: TYPE_MISSION: ([A-Z_]+)", timeout=20)
            assert child.match.group(1) == "ACCEPTED"
        finally:
            child.terminate(force=True)
        down = tmp_path / "down.waypoints"
        assert main(["mission", "download", str(down), "--to", f"127.0.0.1:{d.api_port}"]) == 0
    assert load_mission(down).items == load_mission(wpl).items
