"""MAVProxy driven headless through a pty (pexpect) against ``quadsitl up`` (instance 15).

``wp load`` of a QGC WPL 110 file, ``wp list`` equal to it, ``param show``, ``arm throttle``,
mission start with ``long DO_SET_MODE 1 4 4`` (MAVProxy's ``mode MISSION`` is broken for PX4
vehicles, see MAVLINK_CLIENTS.md §2) and the waypoint progress it prints.
"""

from __future__ import annotations

import re
import shutil
import sys
from pathlib import Path

import pytest

from quadsitl.params import PARAMS

from .daemon_proc import DaemonProcess

pytestmark = pytest.mark.peer
import pexpect  # noqa: E402 - the test extra installs it: a missing client fails

WPL = [
    # seq current frame command p1 p2 p3 p4 lat lon alt autocontinue
    (0, 1, 3, 16, 0.0, 1.0, 0.0, 0.0, 47.397814, 8.545594, 5.0, 1),
    (1, 0, 3, 16, 0.0, 1.0, 0.0, 0.0, 47.397814, 8.545700, 5.0, 1),
    (2, 0, 3, 16, 0.0, 1.0, 0.0, 0.0, 47.397742, 8.545700, 6.0, 1),
]
LIST_LINE = re.compile(r"^(\d+) (\d+) (-?[\d.]+) (-?[\d.]+) (-?[\d.]+) p1=(\S+) p2=(\S+) p3=(\S+) p4=(\S+) cur=(\d) auto=(\d)", re.M)


def _mavproxy() -> str:
    exe = Path(sys.executable).with_name("mavproxy.py")
    return str(exe) if exe.exists() else (shutil.which("mavproxy.py") or "mavproxy.py")


def test_mavproxy_wp_load_list_param_arm_mission(tmp_path):
    wpl = tmp_path / "mission.txt"
    wpl.write_text("QGC WPL 110\n" + "".join("\t".join(str(v) for v in row) + "\n" for row in WPL))
    with DaemonProcess(15, "5") as d:
        child = pexpect.spawn(
            _mavproxy(),
            [f"--master=udpout:127.0.0.1:{d.gcs_port}", "--no-state", "--target-system", str(d.sysid),
             "--default-modules=wp,param,arm,mode,cmdlong,misc"],
            encoding="utf-8", timeout=30, cwd=str(tmp_path), dimensions=(50, 200),
        )
        try:
            child.expect(r"Received (\d+) parameters", timeout=60)
            assert int(child.match.group(1)) == len(PARAMS)
            child.sendline(f"wp load {wpl}")
            child.expect(r"Got MISSION_ACK: TYPE_MISSION: (\w+)", timeout=20)
            assert child.match.group(1) == "ACCEPTED"
            child.sendline("wp list")
            child.expect(r"Requesting (\d+) waypoints", timeout=10)
            assert int(child.match.group(1)) == len(WPL)
            rows = []
            while len(rows) < len(WPL):
                child.expect(LIST_LINE, timeout=10)
                rows.append(child.match.groups())
            for want, got in zip(WPL, rows, strict=True):
                cmd, frame, lat, lon, alt = int(got[0]), int(got[1]), float(got[2]), float(got[3]), float(got[4])
                assert (cmd, frame) == (want[3], want[2])
                # MAVProxy truncates int(deg*1e7): allow one unit of 1e-7 degree
                assert abs(lat - want[8]) <= 2e-7 and abs(lon - want[9]) <= 2e-7
                assert alt == pytest.approx(want[10])
                assert float(got[6]) == pytest.approx(want[5])  # p2 acceptance radius
                assert (int(got[9]), int(got[10])) == (want[1], want[11])
            child.sendline("param show MIS_TAKEOFF_ALT")
            child.expect(r"MIS_TAKEOFF_ALT\s+([\d.]+)", timeout=10)
            assert float(child.match.group(1)) == pytest.approx(2.5)
            child.sendline("arm throttle")
            child.expect(r"Got COMMAND_ACK: COMPONENT_ARM_DISARM: (\w+)", timeout=10)
            assert child.match.group(1) == "ACCEPTED"
            child.sendline("long DO_SET_MODE 1 4 4")
            child.expect(r"Got COMMAND_ACK: DO_SET_MODE: (\w+)", timeout=10)
            assert child.match.group(1) == "ACCEPTED"
            child.expect(r"waypoint 1\b", timeout=60)
            child.expect(r"waypoint 2\b", timeout=40)
            child.expect(r"Mission finished", timeout=40)
        finally:
            child.terminate(force=True)
