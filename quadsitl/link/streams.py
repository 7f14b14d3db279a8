"""Telemetry streams: which messages go out unasked, how often, and single requests.

Intervals are in simulated time (like ``time_boot_ms``). SET_MESSAGE_INTERVAL semantics:
``interval_us = 0`` restores the default, ``−1`` turns the stream off, ``> 0`` sets it;
HEARTBEAT stays at 1 Hz (clients' connection timeouts depend on it).
REQUEST_MESSAGE (and the legacy capability/home requests) queue one message for the next
tick. Event messages (STATUSTEXT, MISSION_ITEM_REACHED) are produced by the link core.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import TypeAlias

from firmware_sim.bus import SensorId
from mission.mavlink_items import CONTROLLERS
from quadsitl.commander.state import Result
from quadsitl.link import convert
from quadsitl.link.codec import LinkStats, M
from quadsitl.link.fastpack import Packed

Outgoing: TypeAlias = "M.MAVLink_message | Packed"  # the hot messages are Packed (link/fastpack.py)
Builder = Callable[[int], "Outgoing | None"]

# message id → default rate (Hz; 0 = only on request)
DEFAULT_RATES_HZ: dict[int, float] = {
    M.MAVLINK_MSG_ID_HEARTBEAT: 1.0,
    M.MAVLINK_MSG_ID_SYS_STATUS: 1.0,
    M.MAVLINK_MSG_ID_ATTITUDE: 20.0,
    M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: 10.0,
    M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: 10.0,
    M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: 10.0,
    M.MAVLINK_MSG_ID_GPS_RAW_INT: 5.0,
    M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: 2.0,
    M.MAVLINK_MSG_ID_HOME_POSITION: 0.5,
    M.MAVLINK_MSG_ID_BATTERY_STATUS: 1.0,
    M.MAVLINK_MSG_ID_MISSION_CURRENT: 2.0,
    M.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: 5.0,
    M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: 2.0,
    M.MAVLINK_MSG_ID_NAMED_VALUE_INT: 1.0,  # CTRL, the controller flying; also sent at each change
    M.MAVLINK_MSG_ID_AUTOPILOT_VERSION: 0.0,
}


def controller_number(name: str | None) -> int:
    """NAMED_VALUE_INT CTRL: the flying controller as QS_CTRL numbers it (0 pid, 1 gpi,
    2 tfl); −1 while the rotors are idle."""
    return CONTROLLERS.index(name) if name in CONTROLLERS else -1


def _period_us(hz: float) -> int | None:
    return None if hz <= 0 else int(round(1e6 / hz))


class Streams:
    def __init__(self, vehicle: convert.VehicleView, stats: LinkStats, system_id: int) -> None:
        self.vehicle = vehicle
        self.stats = stats
        self.system_id = system_id
        self.default_us = {mid: _period_us(hz) for mid, hz in DEFAULT_RATES_HZ.items()}
        self.interval_us: dict[int, int | None] = dict(self.default_us)
        self._next_us: dict[int, int] = {mid: 0 for mid in self.interval_us}
        self._pending: list[int] = []
        self._earliest_us = 0  # no stream is due before this (0: look at every stream)
        v = vehicle
        self.builders: dict[int, Builder] = {
            M.MAVLINK_MSG_ID_HEARTBEAT: lambda t: convert.heartbeat(v.commander),
            M.MAVLINK_MSG_ID_SYS_STATUS: lambda t: convert.sys_status(v, self._drop_rate()),
            M.MAVLINK_MSG_ID_ATTITUDE: lambda t: v.estimate and convert.attitude(t, v.estimate),
            M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION: lambda t: v.estimate and convert.attitude_quaternion(t, v.estimate),
            M.MAVLINK_MSG_ID_LOCAL_POSITION_NED: lambda t: v.estimate and convert.local_position_ned(t, v.estimate),
            M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT: lambda t: v.estimate and convert.global_position_int(t, v.estimate, v.home),
            M.MAVLINK_MSG_ID_GPS_RAW_INT: lambda t: v.estimate and convert.gps_raw_int(t, v.estimate, v.home, self._gps_ok()),
            M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE: lambda t: convert.extended_sys_state(v.commander),
            M.MAVLINK_MSG_ID_HOME_POSITION: lambda t: convert.home_position(t, v.home),
            M.MAVLINK_MSG_ID_BATTERY_STATUS: lambda t: convert.battery_status(v.commander),
            M.MAVLINK_MSG_ID_MISSION_CURRENT: lambda t: convert.mission_current(v.commander),
            M.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED: lambda t: v.target and convert.position_target_local_ned(t, v.target),
            M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT: lambda t: convert.named_value_float(t, "TRK_ERR", v.tracking_error_m),
            M.MAVLINK_MSG_ID_NAMED_VALUE_INT: lambda t: convert.named_value_int(t, "CTRL", controller_number(v.controller)),
            M.MAVLINK_MSG_ID_AUTOPILOT_VERSION: lambda t: convert.autopilot_version(self.system_id),
        }

    def add_stream(self, msg_id: int, builder: Builder, default_hz: float = 0.0) -> None:
        """A stream the embedding runtime provides (e.g. the simulator's SIM_STATE)."""
        self.builders[msg_id] = builder
        self.default_us[msg_id] = self.interval_us[msg_id] = _period_us(default_hz)
        self._next_us[msg_id] = 0
        self._earliest_us = 0

    def _drop_rate(self) -> float:
        s = self.stats
        total = s.messages + s.dropped()
        return s.dropped() / total if total else 0.0

    def _gps_ok(self) -> bool:
        st = self.vehicle.sensor_status
        return st is None or (SensorId.POSITION in st.healthy)

    # ---------------------------------------------------------------- requests
    def set_interval(self, msg_id: int, interval_us: float, t_us: int) -> Result:
        if msg_id not in self.builders:
            return Result.UNSUPPORTED
        if msg_id == M.MAVLINK_MSG_ID_HEARTBEAT:
            return Result.DENIED  # the proof of life clients time out on stays at 1 Hz
        if interval_us > 2**31 - 1:
            return Result.DENIED  # longer than MESSAGE_INTERVAL can report (35 minutes)
        if interval_us == 0:
            self.interval_us[msg_id] = self.default_us[msg_id]
        elif interval_us < 0:
            self.interval_us[msg_id] = None
        else:
            self.interval_us[msg_id] = max(1000, int(interval_us))  # at most 1 kHz
        self._next_us[msg_id] = t_us
        self._earliest_us = 0
        return Result.ACCEPTED

    def message_interval(self, msg_id: int) -> M.MAVLink_message:
        iv = self.interval_us.get(msg_id, None) if msg_id in self.builders else 0
        return M.MAVLink_message_interval_message(msg_id, -1 if iv is None else iv)

    def request(self, msg_id: int) -> Result:
        if msg_id not in self.builders:
            return Result.UNSUPPORTED
        self._pending.append(msg_id)
        return Result.ACCEPTED

    # ---------------------------------------------------------------- tick
    def on_tick(self, t_us: int) -> list[Outgoing]:
        if t_us < self._earliest_us and not self._pending:
            return []  # nothing due before the earliest stream (most ticks at 50 Hz)
        out: list[Outgoing] = []
        builders = self.builders
        for mid in self._pending:
            m = builders[mid](t_us)
            if m is not None:
                out.append(m)
        self._pending.clear()
        nxt = self._next_us
        for mid, iv in self.interval_us.items():
            if iv is None or t_us < nxt[mid]:
                continue
            # next due one period on; if far behind (a stall), restart from now
            due = nxt[mid] + iv
            nxt[mid] = due if due > t_us else t_us + iv
            m = builders[mid](t_us)
            if m is not None:
                out.append(m)
        self._earliest_us = min((nxt[mid] for mid, iv in self.interval_us.items() if iv is not None), default=2**63)
        return out
