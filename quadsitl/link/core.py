"""The link core: bytes in, bytes out, for one vehicle — every microservice wired, no I/O.

``receive(datagram, t_us)`` decodes (counting and dropping what is bad), routes each message
to its service and returns the encoded replies; ``tick(t_us)`` runs the services' timers
(telemetry streams, parameter list pacing, mission re-requests) and turns the commander's
events into STATUSTEXT / MISSION_ITEM_REACHED. ``t_us`` is simulated time; the endpoint
sends whatever comes back to every peer of the vehicle.

``time_scale`` (simulated seconds per wall second) scales the timers that face a peer's
wall clock: mission re-requests, GCS/offboard link-loss timeouts.
"""

from __future__ import annotations

import struct
from collections.abc import Callable

from mission.mavlink_items import MissionItem
from quadsitl.commander.state import ItemReached, Severity, StatusText
from quadsitl.link import convert
from quadsitl.link.codec import Codec, M
from quadsitl.link.commands import CommandService
from quadsitl.link.heartbeat import HeartbeatService
from quadsitl.link.mission import MissionServer
from quadsitl.link.params import ParamService
from quadsitl.link.streams import Streams, controller_number
from quadsitl.params import ParamTable


class LinkCore:
    def __init__(
        self,
        vehicle: convert.VehicleView,
        params: ParamTable,
        *,
        system_id: int = 1,
        component_id: int = 1,
        on_mission: Callable[[tuple[MissionItem, ...]], None] | None = None,
        on_param: Callable[[str, float], None] | None = None,
    ) -> None:
        self.vehicle = vehicle
        self.commander = vehicle.commander
        self.codec = Codec(system_id, component_id)
        self.system_id = system_id
        self.component_id = component_id
        self._on_mission = on_mission
        self._statustext_id = 0
        self._time_scale = 1.0
        self.streams = Streams(vehicle, self.codec.stats, system_id)
        self.commands = CommandService(self.commander, self.streams, vehicle.home, component_id)
        self.params = ParamService(params, component_id, on_change=on_param, say=self.commander.say)
        self.mission = MissionServer(
            on_accept=self._mission_accepted,
            on_set_current=lambda seq, t: self.commander.set_mission_current(seq, t).ok,
            time_scale=lambda: self._time_scale,
            say=self.commander.say,
            component_id=component_id,
        )
        self.mission.items = self.commander.mission
        self._routes: dict[str, Callable] = {}
        for kind in ("COMMAND_LONG", "COMMAND_INT"):
            self._routes[kind] = self.commands.on_message
        for kind in ("PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET"):
            self._routes[kind] = self.params.on_message
        for kind in ("MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK",
                     "MISSION_REQUEST_LIST", "MISSION_REQUEST_INT", "MISSION_REQUEST",
                     "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT"):
            self._routes[kind] = self.mission.on_message
        self.heartbeat = HeartbeatService(self.commander)
        self._routes["HEARTBEAT"] = self.heartbeat.on_message
        self._routes["SET_POSITION_TARGET_LOCAL_NED"] = self._on_offboard
        self._last_mission_current: tuple[int, int] | None = None
        self._last_controller: str | None = None
        self.event_hook: Callable[[object, int], None] | None = None  # logging, rerun
        self.unencodable = 0

    @property
    def time_scale(self) -> float:
        return self._time_scale

    @time_scale.setter
    def time_scale(self, value: float) -> None:
        self._time_scale = value
        self.commander.time_scale = value

    @property
    def stats(self):
        return self.codec.stats

    # ---------------------------------------------------------------- input
    def receive(self, data: bytes, t_us: int) -> list[bytes]:
        out: list[M.MAVLink_message] = []
        for msg in self.codec.decode(data):
            route = self._routes.get(msg.get_type())
            if route is not None:
                out += route(msg, t_us)
        out += self._events(t_us)
        return self.encode(out)

    def handle(self, msg, t_us: int) -> list[M.MAVLink_message]:
        """Route one decoded message (for tests and embedding)."""
        route = self._routes.get(msg.get_type())
        return route(msg, t_us) if route is not None else []

    def _on_offboard(self, msg, t_us: int) -> list:
        if msg.target_component not in (0, self.component_id):
            return []
        target = convert.offboard_target(msg)
        if target is not None:
            self.commander.on_offboard_target(t_us, target)
        return []

    def _mission_accepted(self, items: tuple[MissionItem, ...], t_us: int) -> None:
        self.commander.set_mission(items, t_us)
        if self._on_mission is not None:
            self._on_mission(items)

    # ---------------------------------------------------------------- time
    def tick(self, t_us: int) -> list[bytes]:
        out = self.streams.on_tick(t_us)
        out += self.params.on_tick(t_us)
        out += self.mission.on_tick(t_us)
        out += self._events(t_us)
        return self.encode(out)

    def _events(self, t_us: int) -> list[M.MAVLink_message]:
        out: list[M.MAVLink_message] = []
        for ev in self.commander.drain_events():
            if self.event_hook is not None:
                self.event_hook(ev, t_us)
            if isinstance(ev, StatusText):
                self._statustext_id += 1
                out += convert.statustext(int(ev.severity), ev.text, self._statustext_id)
            elif isinstance(ev, ItemReached):
                out.append(M.MAVLink_mission_item_reached_message(ev.seq))
        ctrl = self.vehicle.controller
        if ctrl != self._last_controller:
            # which controller flies is sent when it changes, not only at the stream rate
            self._last_controller = ctrl
            out.append(convert.named_value_int(t_us, "CTRL", controller_number(ctrl)))
        cur = (self.commander.mission_seq, int(self.commander.mission_state))
        if cur != self._last_mission_current:
            # progress is sent when it happens, not only at the stream rate
            self._last_mission_current = cur
            out.append(convert.mission_current(self.commander))
        return out

    def encode(self, msgs: list[M.MAVLink_message]) -> list[bytes]:
        enc = self.codec.encode
        out = []
        for m in msgs:
            try:
                out.append(enc(m))
            except (struct.error, OverflowError, ValueError, TypeError) as exc:
                self.last_unencodable = f"{m.get_type()}: {exc}"
                # a reply built from a hostile request's values that the wire cannot carry:
                # counted and dropped, never allowed to stop the link
                self.unencodable += 1
        return out

    def say(self, severity: Severity, text: str) -> None:
        self.commander.say(severity, text)
