"""Mission progress seen by a real pymavlink ground station over loopback UDP (instance 48,
``--speed max``): a 40 m square at 10 m/s, a speed the daemon's default controller (the PID)
cannot keep, uploaded with the MISSION protocol, armed and started over the wire.

The true position comes from SIM_STATE (sent only when asked, at 50 Hz simulated; the flight
stack never reads it). Every MISSION_ITEM_REACHED arrives in order, with the true position then
within the item's acceptance radius (param 2 = 2 m horizontally, NAV_MC_ALT_RAD 0.8 m
vertically), and the mission completes: progress follows the vehicle, not the clock.
"""

from __future__ import annotations

import math
import os

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

from mission.geo import geodetic_from_ned

from .daemon_proc import DaemonProcess
from .test_default_controllers import HOME, _truth_ned, vehicle_messages
from .test_pymavlink_peer import connect, upload

pytestmark = pytest.mark.peer
ML = mavutil.mavlink
SQUARE = [(40.0, 0.0), (40.0, 40.0), (0.0, 40.0), (0.0, 0.0)]
ALT_M, SPEED_M_S, ACCEPT_M = 5.0, 10.0, 2.0


def _items() -> list[dict]:
    def item(seq, cmd, frame=ML.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, p=(0.0, 0.0, 0.0, math.nan), x=0, y=0, z=ALT_M):
        return dict(seq=seq, frame=frame, command=cmd, current=0, autocontinue=1, param1=p[0], param2=p[1],
                    param3=p[2], param4=p[3], x=x, y=y, z=z, mission_type=0)

    out = [item(0, ML.MAV_CMD_NAV_TAKEOFF),
           item(1, ML.MAV_CMD_DO_CHANGE_SPEED, ML.MAV_FRAME_MISSION, (1.0, SPEED_M_S, -1.0, 0.0), z=0.0)]
    for k, (n, e) in enumerate(SQUARE):
        lat, lon, _ = geodetic_from_ned((n, e, 0.0), HOME)
        out.append(item(2 + k, ML.MAV_CMD_NAV_WAYPOINT, p=(0.0, ACCEPT_M, 0.0, math.nan),
                        x=round(lat * 1e7), y=round(lon * 1e7)))
    return out


def test_every_item_reached_over_the_wire_is_true_at_a_speed_the_vehicle_cannot_keep():
    items = _items()
    with DaemonProcess(48, speed="max") as d:
        m = connect(d.gcs_port, timeout_s=15.0)
        assert upload(m, items) == ML.MAV_MISSION_ACCEPTED
        m.mav.command_long_send(m.target_system, 1, ML.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                ML.MAVLINK_MSG_ID_SIM_STATE, 20_000, 0, 0, 0, 0, 0)
        m.mav.command_long_send(m.target_system, 1, ML.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        m.mav.command_long_send(m.target_system, 1, ML.MAV_CMD_MISSION_START, 0, 0, 0, 0, 0, 0, 0, 0)
        truth, reached, texts, complete = None, [], [], False
        for msg in vehicle_messages(m, 90.0):
            kind = msg.get_type()
            if kind == "SIM_STATE":
                truth = _truth_ned(msg)
            elif kind == "MISSION_ITEM_REACHED" and (not reached or reached[-1][0] != msg.seq):
                reached.append((msg.seq, truth))
            elif kind == "STATUSTEXT":
                texts.append(msg.text)
            elif kind == "MISSION_CURRENT" and getattr(msg, "mission_state", 0) == 5 and reached:
                complete = True
                break
        m.close()
    assert complete, texts
    assert [s for s, _ in reached] == list(range(len(items))), (reached, texts)
    errs = []
    for seq, p in reached[2:]:
        n, e = SQUARE[seq - 2]
        errs.append((seq, math.hypot(p[0] - n, p[1] - e), abs(p[2] + ALT_M)))
    print("true (horizontal, vertical) error at each waypoint when reported reached:", errs)
    # measured (GPS, over the wire): 1.17-1.38 m horizontally at the three corners flown into at
    # speed, 0.07 m at the last (a stop); 0.03-0.12 m vertically
    assert all(h <= ACCEPT_M and v <= 0.8 for _, h, v in errs), errs
    assert not any("not reached" in t for t in texts), texts
