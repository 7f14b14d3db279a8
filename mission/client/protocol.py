"""The mission protocol, ground side, as sans-I/O transfers (upload, download, clear, command).

Each transfer takes decoded pymavlink messages and the time (float seconds of any monotonic
clock) and returns the messages to send; ``done`` / ``ok`` / ``error`` say how it ended and
``progress`` how far it got. Per ``mavlink-devguide: services/mission.md``:

- upload: MISSION_COUNT → answer each MISSION_REQUEST_INT (or legacy MISSION_REQUEST) with
  MISSION_ITEM_INT → the final MISSION_ACK. COUNT is repeated while nothing is requested;
- download: MISSION_REQUEST_LIST → MISSION_COUNT → MISSION_REQUEST_INT per item → our final
  MISSION_ACK; items are validated with ``mission.mavlink_items.item_from_wire``;
- clear: MISSION_CLEAR_ALL → MISSION_ACK;
- command: COMMAND_LONG → COMMAND_ACK (arming, mission start).

Retries follow the protocol (PX4's timings): a request without its answer for ``retry_s``
(250 ms) is sent again, up to ``max_retries`` (20: 5 s without progress) times, then the
transfer fails. The timer restarts only on the transfer's own messages — an answer from the
vehicle, addressed to us, that moves it on — never on telemetry or on traffic for another
ground station (the vehicle's replies reach every peer). An upload also repeats the last
item it sent, so a lost final MISSION_ACK is asked for again (the vehicle repeats it).
STATUSTEXTs from the vehicle during a transfer are kept, so a refusal can say why.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as mav

from mission.mavlink_items import MissionItem, MissionItemError, MissionResult, item_from_wire, item_to_wire

_ITEM_FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "param4",
                "x", "y", "z", "mission_type")


@dataclass
class Transfer:
    target: tuple[int, int]  # vehicle (sysid, compid)
    retry_s: float = 0.25
    max_retries: int = 20
    source: tuple[int, int] = (254, 190)  # our own (sysid, compid): what the vehicle replies to
    done: bool = False
    ok: bool = False
    error: str | None = None
    result: int | None = None  # MAV_MISSION_RESULT / MAV_RESULT of the final ack
    statustexts: list[str] = field(default_factory=list)
    _last_sent: list = field(default_factory=list)
    _last_t: float = 0.0
    _retries: int = 0

    def _send(self, msgs: list, t: float) -> list:
        self._last_sent, self._last_t, self._retries = msgs, t, 0
        return msgs

    def _finish(self, ok: bool, error: str | None = None, result: int | None = None) -> None:
        self.done, self.ok, self.error, self.result = True, ok, error, result

    def _from_vehicle(self, msg) -> bool:
        return msg.get_srcSystem() == self.target[0] and msg.get_srcComponent() == self.target[1]

    def _for_us(self, msg) -> bool:
        ts, tc = getattr(msg, "target_system", 0), getattr(msg, "target_component", 0)
        return ts in (0, self.source[0]) and tc in (0, self.source[1])

    def on_message(self, msg, t: float) -> list:
        if self.done or not self._from_vehicle(msg):
            return []
        if msg.get_type() == "STATUSTEXT":
            self.statustexts.append(msg.text if isinstance(msg.text, str) else msg.text.decode(errors="replace"))
            return []
        if not self._for_us(msg):
            return []  # another ground station's transfer
        return self.handle(msg, t)  # what moves the transfer on restarts the timer (``_send``)

    def on_tick(self, t: float) -> list:
        if self.done or t - self._last_t < self.retry_s:
            return []
        self._retries += 1
        if self._retries > self.max_retries:
            self._finish(False, f"no answer from the vehicle after {self.max_retries} retries ({self.describe()})")
            return []
        self._last_t = t
        return list(self._last_sent)

    # overridden
    def start(self, t: float) -> list:
        raise NotImplementedError

    def handle(self, msg, t: float) -> list:
        raise NotImplementedError

    def describe(self) -> str:
        return ""

    @property
    def progress(self) -> tuple[int, int]:
        return (0, 0)


def _result_name(result: int) -> str:
    try:
        return MissionResult(result).name
    except ValueError:
        return str(result)


@dataclass
class Upload(Transfer):
    items: tuple[MissionItem, ...] = ()
    _requested: int = -1
    _sent_items: set = field(default_factory=set)

    def start(self, t: float) -> list:
        return self._send([mav.MAVLink_mission_count_message(*self.target, len(self.items), 0)], t)

    def describe(self) -> str:
        return f"upload, {self._requested + 1}/{len(self.items)} items requested"

    @property
    def progress(self) -> tuple[int, int]:
        return (len(self._sent_items), len(self.items))

    def handle(self, msg, t: float) -> list:
        kind = msg.get_type()
        if kind in ("MISSION_REQUEST_INT", "MISSION_REQUEST") and msg.mission_type == 0:
            if not 0 <= msg.seq < len(self.items):
                self._finish(False, f"vehicle asked for item {msg.seq} of {len(self.items)}")
                return [mav.MAVLink_mission_ack_message(*self.target, MissionResult.INVALID_SEQUENCE, 0)]
            self._requested = max(self._requested, msg.seq)
            self._sent_items.add(msg.seq)
            wire = item_to_wire(self.items[msg.seq])
            # sent again if nothing follows: the vehicle re-requests a lost item, and a
            # repeated last item asks for a lost final ACK
            return self._send([mav.MAVLink_mission_item_int_message(*self.target, **wire)], t)
        if kind == "MISSION_ACK" and msg.mission_type == 0:
            if msg.type == MissionResult.ACCEPTED:
                if len(self._sent_items) < len(self.items):
                    self._finish(False, f"vehicle accepted after {len(self._sent_items)} of {len(self.items)} items", msg.type)
                else:
                    self._finish(True, None, msg.type)
            else:
                seq = max(self._sent_items) if self._sent_items else None
                item = f"item {seq} ({self.items[seq].name})" if seq is not None else "the mission"
                why = f": {self.statustexts[-1]}" if self.statustexts else ""
                self._finish(False, f"vehicle refused {item}: {_result_name(msg.type)}{why}", msg.type)
        return []


@dataclass
class Download(Transfer):
    items: list[MissionItem] = field(default_factory=list)
    count: int | None = None

    def start(self, t: float) -> list:
        return self._send([mav.MAVLink_mission_request_list_message(*self.target, 0)], t)

    def describe(self) -> str:
        return f"download, {len(self.items)}/{self.count if self.count is not None else '?'} items"

    @property
    def progress(self) -> tuple[int, int]:
        return (len(self.items), self.count or 0)

    def _request_next(self, t: float) -> list:
        return self._send([mav.MAVLink_mission_request_int_message(*self.target, len(self.items), 0)], t)

    def _ack(self, result: int) -> list:
        return [mav.MAVLink_mission_ack_message(*self.target, result, 0)]

    def handle(self, msg, t: float) -> list:
        kind = msg.get_type()
        if kind == "MISSION_COUNT" and msg.mission_type == 0 and self.count is None:
            self.count = msg.count
            if msg.count == 0:
                self._finish(True)
                return self._ack(MissionResult.ACCEPTED)
            return self._request_next(t)
        if kind in ("MISSION_ITEM_INT", "MISSION_ITEM") and msg.mission_type == 0 and self.count is not None:
            if msg.seq != len(self.items):
                return []
            fields = {name: getattr(msg, name) for name in _ITEM_FIELDS}
            try:
                self.items.append(item_from_wire(**fields, int_encoded=kind == "MISSION_ITEM_INT"))
            except MissionItemError as exc:
                self._finish(False, f"vehicle sent a bad item: {exc}", exc.result)
                return self._ack(exc.result)
            if len(self.items) == self.count:
                self._finish(True)
                return self._ack(MissionResult.ACCEPTED)
            return self._request_next(t)
        if kind == "MISSION_ACK" and msg.mission_type == 0 and msg.type != MissionResult.ACCEPTED:
            self._finish(False, f"vehicle ended the download: {_result_name(msg.type)}", msg.type)
        return []


@dataclass
class Clear(Transfer):
    def start(self, t: float) -> list:
        return self._send([mav.MAVLink_mission_clear_all_message(*self.target, 0)], t)

    def describe(self) -> str:
        return "clear"

    def handle(self, msg, t: float) -> list:
        if msg.get_type() == "MISSION_ACK" and msg.mission_type == 0:
            ok = msg.type == MissionResult.ACCEPTED
            self._finish(ok, None if ok else f"vehicle refused to clear: {_result_name(msg.type)}", msg.type)
        return []


@dataclass
class Command(Transfer):
    command: int = 0
    params: tuple[float, ...] = (0.0,) * 7

    def start(self, t: float) -> list:
        p = list(self.params) + [0.0] * (7 - len(self.params))
        return self._send([mav.MAVLink_command_long_message(*self.target, self.command, 0, *p)], t)

    def describe(self) -> str:
        return f"command {self.command}"

    def handle(self, msg, t: float) -> list:
        if msg.get_type() == "COMMAND_ACK" and msg.command == self.command:
            if msg.result == mav.MAV_RESULT_IN_PROGRESS:
                return []
            ok = msg.result == mav.MAV_RESULT_ACCEPTED
            name = mav.enums["MAV_RESULT"][msg.result].name if msg.result in mav.enums["MAV_RESULT"] else str(msg.result)
            why = f": {self.statustexts[-1]}" if self.statustexts and not ok else ""
            self._finish(ok, None if ok else f"command refused: {name}{why}", msg.result)
        return []


NAN = math.nan
