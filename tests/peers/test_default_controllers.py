"""The daemon's default flight, seen by pymavlink over loopback: QGroundControl missions
(``.plan``) on GPS, flown by GPI (waypoints) and TFL (splines) with no parameter set and no
controller item (the test reads QS_CTRL and QS_CTRL_GND: their defaults, 3).

``mission/examples/missions/waypoints.yaml`` and ``splines.yaml``, converted to ``.plan``.
Instances 46–47, ``--speed 8``, the iris profile's GPS with its default noise. The vehicle's
own report of which controller flies (NAMED_VALUE_INT ``CTRL``, and a STATUSTEXT at each
engagement) is read at each MISSION_ITEM_REACHED; the true position comes from SIM_STATE,
which the daemon sends only when asked (SET_MESSAGE_INTERVAL): the simulator's truth on the
wire, never read by the flight stack. Errors are measured against the true position:

- waypoints (a stop at each): the truth when the item is reported reached, after the hold
  (the vehicle settled on it), and the closest approach of the true track flown by GPI;
- spline waypoints (a path: TFL tracks the speed along it, so it passes each point later
  than the nominal time that reports it reached): the closest approach of the true track.
"""

from __future__ import annotations

import math
import os
import struct
import time
from pathlib import Path

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

from mission.formats import load_mission
from mission.geo import GeoPoint, ned_from_geodetic
from mission.mavlink_items import Cmd
from quadsitl.cli import main
from quadsitl.guidance.mission import item_ned

from .daemon_proc import DaemonProcess
from .test_pymavlink_peer import connect

pytestmark = pytest.mark.peer
ML = mavutil.mavlink
SPEED = "8"
HOME = GeoPoint(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)
CTRL_NAMES = {-1: None, 0: "pid", 1: "gpi", 2: "tfl"}

EXAMPLES = Path(__file__).resolve().parents[2] / "mission" / "examples" / "missions"


def _command(m, cmd: int, *params: float) -> None:
    p = list(params) + [0.0] * (7 - len(params))
    m.mav.command_long_send(m.target_system, 1, cmd, 0, *p)


def _read_default_controllers(m) -> None:
    """QS_CTRL and QS_CTRL_GND as the vehicle reports them, never set: 3, the paper controllers."""
    for name in (b"QS_CTRL", b"QS_CTRL_GND"):
        m.mav.param_request_read_send(m.target_system, 1, name, -1)
        echo = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=5.0,
                            condition=f"PARAM_VALUE.param_id == '{name.decode()}'")
        assert echo is not None, name
        # an INT32 parameter travels bytewise in the float field (as PX4 sends it)
        assert struct.unpack("<i", struct.pack("<f", echo.param_value))[0] == 3, echo.param_value


def _truth_ned(msg) -> tuple[float, float, float]:
    return ned_from_geodetic(msg.lat_int * 1e-7, msg.lon_int * 1e-7, msg.alt, HOME)


def vehicle_messages(m, wall_s: float):
    """The vehicle's messages for at most ``wall_s`` seconds, as a ground station that sends
    a heartbeat every 0.5 s (the link-loss timer listens to it)."""
    last_hb, deadline = 0.0, time.monotonic() + wall_s
    while time.monotonic() < deadline:
        if time.monotonic() - last_hb > 0.5:
            m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            last_hb = time.monotonic()
        msg = m.recv_match(blocking=True, timeout=0.2)
        if msg is not None and msg.get_srcSystem() == m.target_system:
            yield msg


def _fly(tmp_path: Path, instance: int, example: str, wall_s: float = 60.0) -> dict:
    """Upload ``example`` as a QGC .plan, arm, start; follow the flight until the mission is done."""
    plan = tmp_path / "m.plan"
    assert main(["mission", "convert", str(EXAMPLES / example), str(plan), "--global"]) == 0
    items = load_mission(plan).items
    run = {"items": items, "reached": {}, "track": [], "ctrl_seen": [], "texts": [], "complete": False}
    with DaemonProcess(instance, speed=SPEED) as d:
        assert main(["mission", "upload", str(plan), "--to", f"127.0.0.1:{d.api_port}"]) == 0
        m = connect(d.gcs_port, timeout_s=15.0)
        m.mav.command_long_send(m.target_system, 1, ML.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                ML.MAVLINK_MSG_ID_SIM_STATE, 50_000, 0, 0, 0, 0, 0)  # 20 Hz simulated
        _read_default_controllers(m)
        time.sleep(1.0)
        _command(m, ML.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
        _command(m, ML.MAV_CMD_MISSION_START, 0.0, 0.0)
        ctrl, truth = None, None
        for msg in vehicle_messages(m, wall_s):
            kind = msg.get_type()
            if kind == "SIM_STATE":
                truth = _truth_ned(msg)
                run["track"].append((truth, ctrl))
            elif kind == "NAMED_VALUE_INT" and msg.name.rstrip("\x00") == "CTRL":
                ctrl = CTRL_NAMES.get(msg.value, f"?{msg.value}")
                if not run["ctrl_seen"] or run["ctrl_seen"][-1] != ctrl:
                    run["ctrl_seen"].append(ctrl)
            elif kind == "MISSION_ITEM_REACHED":
                run["reached"][msg.seq] = (truth, ctrl, len(run["track"]))
            elif kind == "STATUSTEXT":
                run["texts"].append(msg.text)
            elif kind == "MISSION_CURRENT" and getattr(msg, "mission_state", 0) == 5 and run["reached"]:
                run["complete"] = True
                break
        m.close()
    return run


def _closest_m(track, point) -> float:
    return min(math.dist(p, point) for p, _ in track)


def test_a_qgc_waypoint_mission_on_gps_is_flown_by_gpi(tmp_path):
    run = _fly(tmp_path, 46, "waypoints.yaml")
    items = run["items"]
    assert run["complete"], run["texts"]
    assert set(run["reached"]) == set(range(len(items)))
    assert "Controller gpi: GPI trajectory tracking" in run["texts"]
    assert not any("Controller pid" in t or "Controller tfl" in t for t in run["texts"]), run["texts"]
    assert run["ctrl_seen"][0] in (None, "gpi") and set(run["ctrl_seen"]) <= {None, "gpi"}
    report = []
    for it in items:
        if it.command != Cmd.NAV_WAYPOINT:
            continue
        wp = item_ned(it, HOME, (0.0, 0.0, 0.0))
        truth, ctrl, k = run["reached"][it.seq]
        settled = run["track"][min(k + 30, len(run["track"]) - 1)][0]  # 1.5 s later, still holding
        report.append((it.seq, ctrl, math.dist(truth, wp), math.dist(settled, wp)))
    flown = [(p, c) for p, c in run["track"] if c == "gpi"]
    closest = [(it.seq, _closest_m(flown, item_ned(it, HOME, (0.0, 0.0, 0.0))))
               for it in items if it.command == Cmd.NAV_WAYPOINT]
    print("waypoint: controller, true error when reached, after 1.5 s of hold:", report)
    print("waypoint: closest true approach while GPI flew:", closest)
    assert all(ctrl == "gpi" for _, ctrl, _, _ in report), report
    # measured (2 runs): closest approach 0.027-0.060 m (GPS fixes, the profile's noise)
    assert max(e for _, e in closest) < 0.18, closest
    # measured (6 runs): reached 0.11–0.29 m, settled 0.10–0.20 m (GPS fixes with the profile's noise)
    assert max(e for _, _, e, _ in report) < 0.6, report
    assert max(e for _, _, _, e in report) < 0.5, report
    touchdown = run["track"][-1][0]
    assert abs(touchdown[2]) < 0.05 and math.hypot(touchdown[0], touchdown[1]) < 0.6, touchdown


def test_a_qgc_spline_mission_on_gps_is_flown_by_tfl(tmp_path):
    run = _fly(tmp_path, 47, "splines.yaml")
    items = run["items"]
    assert run["complete"], run["texts"]
    assert set(run["reached"]) == set(range(len(items)))
    texts = run["texts"]
    assert "Controller tfl: TFL path following" in texts and "Controller gpi: GPI trajectory tracking" in texts
    # GPI takes off and brings it to the path, TFL flies the path, GPI lands
    assert [c for c in run["ctrl_seen"] if c is not None] == ["gpi", "tfl", "gpi"], run["ctrl_seen"]
    report = []
    flown = [(p, c) for p, c in run["track"] if c == "tfl"]
    for it in items:
        if it.command != Cmd.NAV_SPLINE_WAYPOINT:
            continue
        wp = item_ned(it, HOME, (0.0, 0.0, 0.0))
        _, ctrl, _ = run["reached"][it.seq]
        report.append((it.seq, ctrl, _closest_m(flown, wp)))
    print("spline waypoint: controller when reached, closest true approach:", report)
    # the first point is where the path starts: reached as GPI hands over to TFL
    assert report[0][1] in ("gpi", "tfl") and all(ctrl == "tfl" for _, ctrl, _ in report[1:]), report
    # measured (6 runs): closest approach 0.03–0.26 m along the path, 0.29–0.37 m at its end
    # (TFL's point stabilisation stops short of the end point; the gate passes within 1 m)
    assert max(e for _, _, e in report[:-1]) < 0.5 and report[-1][2] < 0.9, report
