"""COMMAND_LONG / COMMAND_INT: each one answered with a COMMAND_ACK targeted at its sender.

Commands addressed to component 0 (broadcast) or ours are executed; unknown ones get
UNSUPPORTED. Unused parameters may be NaN (MAVSDK sends NaN, MAVProxy 0). Positions in
COMMAND_INT are degrees·1e7 in ``x``/``y``; in COMMAND_LONG degrees in param5/param6.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from mission.geo import GeoPoint
from quadsitl.commander.commander import Commander
from quadsitl.commander.state import Reply, Result
from quadsitl.link import convert
from quadsitl.link.codec import M
from quadsitl.link.streams import Streams

_FORCE_MAGIC = 21196.0  # ARM_DISARM param2 that forces the operation (PX4/ArduPilot)


def _nan(v: float) -> bool:
    return v is None or not math.isfinite(v)


class CommandService:
    def __init__(self, commander: Commander, streams: Streams, home: GeoPoint, component_id: int = 1) -> None:
        self.commander = commander
        self.streams = streams
        self.home = home
        self.component_id = component_id
        self.handlers: dict[int, Callable[..., Result | Reply]] = {
            M.MAV_CMD_COMPONENT_ARM_DISARM: self._arm,
            M.MAV_CMD_DO_SET_MODE: self._set_mode,
            M.MAV_CMD_NAV_TAKEOFF: self._takeoff,
            M.MAV_CMD_NAV_LAND: lambda c, t: self.commander.land(t),
            M.MAV_CMD_NAV_RETURN_TO_LAUNCH: lambda c, t: self.commander.set_mode(convert.Mode.RTL, t),
            M.MAV_CMD_MISSION_START: self._mission_start,
            M.MAV_CMD_DO_SET_MISSION_CURRENT: lambda c, t: self.commander.set_mission_current(int(c.p[0]), t),
            M.MAV_CMD_DO_REPOSITION: self._reposition,
            M.MAV_CMD_DO_CHANGE_SPEED: self._change_speed,
            M.MAV_CMD_DO_PAUSE_CONTINUE: self._pause_continue,
            M.MAV_CMD_SET_MESSAGE_INTERVAL: self._set_interval,
            M.MAV_CMD_GET_MESSAGE_INTERVAL: self._get_interval,
            M.MAV_CMD_REQUEST_MESSAGE: lambda c, t: self.streams.request(int(c.p[0])),
            M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES: lambda c, t: self.streams.request(M.MAVLINK_MSG_ID_AUTOPILOT_VERSION),
            M.MAV_CMD_GET_HOME_POSITION: lambda c, t: self.streams.request(M.MAVLINK_MSG_ID_HOME_POSITION),
        }
        self._extra: list[M.MAVLink_message] = []
        self.unsupported = 0

    def on_message(self, msg, t_us: int) -> list[M.MAVLink_message]:
        kind = msg.get_type()
        if kind not in ("COMMAND_LONG", "COMMAND_INT"):
            return []
        if msg.target_component not in (0, self.component_id):
            return []
        cmd = _Cmd(msg)
        handler = self.handlers.get(msg.command)
        if handler is None:
            self.unsupported += 1
            result = Result.UNSUPPORTED
        else:
            try:
                r = handler(cmd, t_us)
            except (ValueError, OverflowError, KeyError, IndexError):
                r = Result.DENIED  # unusable parameters (NaN where a number is needed, ...)
            result = r.result if isinstance(r, Reply) else r
        ack = M.MAVLink_command_ack_message(
            msg.command, convert.RESULT_TO_MAV[result], 0, 0, msg.get_srcSystem(), msg.get_srcComponent()
        )
        out = [ack, *self._extra]
        self._extra.clear()
        return out

    # ---------------------------------------------------------------- handlers
    def _arm(self, c: _Cmd, t_us: int) -> Reply:
        force = c.p[1] == _FORCE_MAGIC
        if c.p[0] == 1.0:
            return self.commander.arm(t_us, force=force)
        if c.p[0] == 0.0:
            return self.commander.disarm(t_us, force=force)
        return Reply(Result.DENIED, "param1 must be 0 or 1")

    def _set_mode(self, c: _Cmd, t_us: int) -> Reply | Result:
        base = int(c.p[0]) if not _nan(c.p[0]) else 0
        if not base & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED:
            return Result.DENIED
        main = int(c.p[1]) if not _nan(c.p[1]) else 0
        sub = int(c.p[2]) if not _nan(c.p[2]) else 0
        mode = convert.mode_from_px4(main, sub)
        if mode is None:
            return Result.UNSUPPORTED
        if mode is convert.Mode.MISSION:
            return self.commander.start_mission(t_us) if self.commander.mission else self.commander.set_mode(mode, t_us)
        return self.commander.set_mode(mode, t_us)

    def _takeoff(self, c: _Cmd, t_us: int) -> Reply:
        alt = None if _nan(c.p[6]) else c.p[6] - self.home.alt_amsl_m  # p7 is AMSL (PX4, QGC)
        return self.commander.takeoff(t_us, alt)

    def _mission_start(self, c: _Cmd, t_us: int) -> Reply:
        first = None if _nan(c.p[0]) else int(c.p[0])
        return self.commander.start_mission(t_us, first)

    def _reposition(self, c: _Cmd, t_us: int) -> Reply:
        speed = None if _nan(c.p[0]) or c.p[0] <= 0 else c.p[0]
        yaw = None if _nan(c.p[3]) else math.radians(c.p[3])
        pos = None
        if not (_nan(c.lat_e7) or _nan(c.lon_e7)) and not (c.lat_e7 == 0 and c.lon_e7 == 0):
            alt = c.p[6]
            if _nan(alt):
                alt = -self.commander.reference(t_us).pos_ned_m[2]
                frame = M.MAV_FRAME_GLOBAL_RELATIVE_ALT
            else:
                frame = c.frame
            pos = convert.ned_from_global_int(int(c.lat_e7), int(c.lon_e7), alt, frame, self.home)
        if speed is not None:
            self.commander.change_speed(speed)
        return self.commander.reposition(t_us, pos, yaw, speed)

    def _change_speed(self, c: _Cmd, t_us: int) -> Reply | Result:
        if _nan(c.p[1]) or c.p[1] < 0:
            return Result.ACCEPTED  # −1 / unset: no change
        return self.commander.change_speed(c.p[1])

    def _pause_continue(self, c: _Cmd, t_us: int) -> Reply:
        if c.p[0] == 0.0:
            return self.commander.set_mode(convert.Mode.HOLD, t_us)
        return self.commander.start_mission(t_us)

    def _set_interval(self, c: _Cmd, t_us: int) -> Result:
        if _nan(c.p[0]) or _nan(c.p[1]):
            return Result.DENIED
        return self.streams.set_interval(int(c.p[0]), c.p[1], t_us)

    def _get_interval(self, c: _Cmd, t_us: int) -> Result:
        if _nan(c.p[0]) or not 0 <= c.p[0] <= 0xFFFF:
            return Result.DENIED
        self._extra.append(self.streams.message_interval(int(c.p[0])))
        return Result.ACCEPTED


class _Cmd:
    """COMMAND_LONG and COMMAND_INT seen the same way: p[0..6], plus lat/lon·1e7 and frame."""

    __slots__ = ("p", "lat_e7", "lon_e7", "frame")

    def __init__(self, msg) -> None:
        if msg.get_type() == "COMMAND_INT":
            self.p = (msg.param1, msg.param2, msg.param3, msg.param4, float(msg.x), float(msg.y), msg.z)
            self.lat_e7, self.lon_e7 = float(msg.x), float(msg.y)
            self.frame = msg.frame
        else:
            self.p = (msg.param1, msg.param2, msg.param3, msg.param4, msg.param5, msg.param6, msg.param7)
            self.lat_e7 = msg.param5 * 1e7 if not _nan(msg.param5) else math.nan
            self.lon_e7 = msg.param6 * 1e7 if not _nan(msg.param6) else math.nan
            self.frame = M.MAV_FRAME_GLOBAL
