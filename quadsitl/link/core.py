"""The link core: bytes in, bytes out, for one vehicle — every microservice wired, no I/O.

``receive(datagram, t_us)`` decodes (counting and dropping what is bad), routes each message
to its service and returns the encoded replies; ``tick(t_us)`` runs the services' timers
(telemetry streams, parameter list pacing, mission re-requests) and turns the commander's
events into STATUSTEXT / MISSION_ITEM_REACHED. ``t_us`` is simulated time; the endpoint
sends whatever comes back to every peer of the vehicle.

``time_scale`` (simulated seconds per wall second) scales the timers that face a peer's
wall clock: mission re-requests, GCS/offboard link-loss timeouts.

Security is decided here, before a message reaches its service:

- **Signing** (a ``signing.Verifier``, from ``quadsitl up --signing-key``): messages that change
  the vehicle (``CHANGES``: commands other than the read-only ``READ_COMMANDS``, mission writes,
  clear, set current, parameter sets, offboard setpoints, SETUP_SIGNING) run only when signed
  with the key; unsigned ones are dropped and counted (``stats.unsigned_dropped``); with
  ``signing_required="all"`` every unsigned message is. Without a key SETUP_SIGNING is refused:
  only a link that is already signed may change its key.
- **Admission**: after each ``receive``, ``last_admission`` says what the datagram proved
  about its source — ``NONE`` (no frame with a valid CRC: no reply, no state), ``FRAME``,
  ``ADMIT`` (an accepted HEARTBEAT) or ``SIGNED`` (a frame signed with our key); the endpoint
  bounds what a source that is not admitted gets back, and evicts signed peers last.
- **The controlling peer**: the (source, system, component) that last had a vehicle-changing
  command accepted (arming is one). Only its GCS heartbeats feed the data-link-loss timer (any
  GCS before anyone commanded); with a key, any GCS heartbeat signed with it does.
- **Durable before acknowledged**: with ``persist`` (the daemon's state store), a reply to a
  message that changed the parameters or the mission is held until ``durable(kind, version)``
  says that version is on disk; if the write failed, a mission ACK says ERROR and a parameter
  echo is not sent (the ground station retries). Consecutive identical answers waiting for
  the same file are merged into one (a flood of clears gets about one ACK per write).
"""

from __future__ import annotations

import dataclasses
import enum
import struct
from collections.abc import Callable, Hashable

from mission.mavlink_items import MissionItem
from quadsitl.commander.state import ItemReached, Severity, StatusText
from quadsitl.link import convert
from quadsitl.link.codec import Codec, M
from quadsitl.link.commands import CommandService
from quadsitl.link.heartbeat import HeartbeatService
from quadsitl.link.mission import MissionServer
from quadsitl.link.params import ParamService
from quadsitl.link.signing import Verdict, Verifier
from quadsitl.link.streams import Outgoing, Streams, controller_number
from quadsitl.params import ParamTable

READ_COMMANDS = frozenset({
    M.MAV_CMD_REQUEST_MESSAGE, M.MAV_CMD_GET_MESSAGE_INTERVAL, M.MAV_CMD_REQUEST_AUTOPILOT_CAPABILITIES,
    M.MAV_CMD_GET_HOME_POSITION, M.MAV_CMD_REQUEST_PROTOCOL_VERSION,
})
CHANGES = frozenset({
    "COMMAND_LONG", "COMMAND_INT", "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK",
    "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT", "PARAM_SET", "SET_POSITION_TARGET_LOCAL_NED", "SETUP_SIGNING",
})
_WRITES = {"MISSION_COUNT": "mission", "MISSION_ITEM_INT": "mission", "MISSION_ITEM": "mission",
           "MISSION_CLEAR_ALL": "mission", "PARAM_SET": "params"}  # message → the state its reply reports
MAX_HELD = 4096  # replies waiting for a durable write (beyond: the oldest are dropped, never sent early)


class Admission(enum.IntEnum):
    NONE = 0  # no frame with a valid CRC
    FRAME = 1  # a valid frame, nothing that admits
    ADMIT = 2  # an accepted HEARTBEAT
    SIGNED = 3  # a frame signed with our key


def changes_vehicle(msg) -> bool:
    kind = msg.get_type()
    if kind not in CHANGES:
        return False
    return not (kind in ("COMMAND_LONG", "COMMAND_INT") and msg.command in READ_COMMANDS)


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
        verifier: Verifier | None = None,
        signing_required: str = "changes",
        persist: Callable[[str, int], None] | None = None,
        on_signing_key: Callable[[bytes], None] | None = None,
    ) -> None:
        if signing_required not in ("changes", "all"):
            raise ValueError("signing_required is 'changes' or 'all'")
        self.vehicle = vehicle
        self.commander = vehicle.commander
        self.codec = Codec(system_id, component_id, verifier)
        self.verifier = verifier
        self.signing_required = signing_required
        self._on_param = on_param
        self._persist = persist
        self._on_signing_key = on_signing_key
        self.versions = {"mission": 0, "params": 0}
        self._durable_versions = dict(self.versions)
        self._held: list[tuple[str, int, list]] = []
        self.held_dropped = 0
        self.held_merged = 0
        self.last_admission = Admission.NONE
        self.controller: tuple | None = None  # (source, system, component) in control
        self._source: Hashable = None
        self.system_id = system_id
        self.component_id = component_id
        self._on_mission = on_mission
        self._planned = None  # the plan of the mission being accepted (mission_checked)
        self._statustext_id = 0
        self._time_scale = 1.0
        self.streams = Streams(vehicle, self.codec.stats, system_id)
        self.commands = CommandService(self.commander, self.streams, vehicle.home, component_id)
        self.params = ParamService(params, component_id, on_change=self._param_changed, say=self.commander.say)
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
        self.heartbeat = HeartbeatService(self.commander, feeds_link=self._feeds_link)
        self._routes["HEARTBEAT"] = self.heartbeat.on_message
        self._routes["SET_POSITION_TARGET_LOCAL_NED"] = self._on_offboard
        self._routes["SETUP_SIGNING"] = self._on_setup_signing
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
    def receive(self, data: bytes, t_us: int, source: Hashable = None) -> list[bytes]:
        """Replies to one datagram from ``source`` (the peer's address, or None)."""
        out: list[M.MAVLink_message] = []
        self._source = source
        level = Admission.NONE
        for msg in self.codec.decode(data):
            if not self._allowed(msg):
                self.codec.stats.unsigned_dropped += 1
                continue
            if msg._verdict is Verdict.GOOD:
                level = Admission.SIGNED
            elif msg.get_type() == "HEARTBEAT":
                level = max(level, Admission.ADMIT)
            out += self._route(msg, t_us)
        self.last_admission = max(level, Admission.FRAME if self.codec.last_valid else Admission.NONE)
        out += self._events(t_us)
        return self.encode(out)

    def _allowed(self, msg) -> bool:
        if self.verifier is None or getattr(msg, "_verdict", Verdict.UNSIGNED) is Verdict.GOOD:
            return True
        return self.signing_required != "all" and not changes_vehicle(msg)

    def _route(self, msg, t_us: int) -> list[M.MAVLink_message]:
        route = self._routes.get(msg.get_type())
        if route is None:
            return []
        replies = route(msg, t_us)
        kind = msg.get_type()
        if kind in ("COMMAND_LONG", "COMMAND_INT") and changes_vehicle(msg) and replies \
                and replies[0].result == M.MAV_RESULT_ACCEPTED:
            self.controller = (self._source, msg.get_srcSystem(), msg.get_srcComponent())
        state = _WRITES.get(kind)
        if self._persist is not None and replies and state is not None \
                and self._durable_versions[state] < self.versions[state]:
            # the reply reports a state not yet on disk (a change just made, or an ACK repeated
            # while the write is under way): it waits for the write
            self._hold(state, self.versions[state], replies)
            return []
        return replies

    def handle(self, msg, t_us: int) -> list[M.MAVLink_message]:
        """Route one decoded message (for tests and embedding)."""
        return self._route(msg, t_us)

    def _feeds_link(self, msg) -> bool:
        """Whether a GCS heartbeat counts as the controlling ground station's proof of life."""
        if self.verifier is not None:
            return getattr(msg, "_verdict", Verdict.UNSIGNED) is Verdict.GOOD
        return self.controller is None or self.controller == (self._source, msg.get_srcSystem(), msg.get_srcComponent())

    def _on_setup_signing(self, msg, t_us: int) -> list:
        if msg.target_component not in (0, self.component_id):
            return []
        if self.verifier is None or getattr(msg, "_verdict", None) is not Verdict.GOOD:
            return []  # only a link already signed with our key may set a new one
        key = bytes(msg.secret_key)
        if not any(key):
            self.commander.say(Severity.WARNING, "SETUP_SIGNING: signing cannot be switched off over the link")
            return []
        self.codec.set_key(key)
        self.verifier.timestamp = max(self.verifier.timestamp, int(msg.initial_timestamp) & (2**48 - 1))
        if self._on_signing_key is not None:
            self._on_signing_key(key)
        self.commander.say(Severity.NOTICE, "Signing key changed")
        return []

    # ---------------------------------------------------------------- durability
    def state_changed(self, kind: str) -> None:
        """``kind`` ("params" or "mission") changed: a new version, handed to ``persist``."""
        self.versions[kind] += 1
        if self._persist is not None:
            self._persist(kind, self.versions[kind])

    def _param_changed(self, name: str, value: float) -> None:
        if self._on_param is not None:
            self._on_param(name, value)  # may veto (ParamError) before anything is persisted
        self.state_changed("params")

    def _hold(self, kind: str, version: int, replies: list) -> None:
        held = self._held
        if held and held[-1][0] == kind and held[-1][2] == replies:
            # the same answer as the one already waiting (a flood of one request, or a retry),
            # with no other change of this state between them: what it says is true once the
            # earlier change is on disk, so one answer goes then (not one per request)
            self.held_merged += 1
            return
        held.append((kind, version, replies))
        if len(self._held) > MAX_HELD:
            del self._held[0]
            self.held_dropped += 1

    def durable(self, kind: str, version: int, ok: bool, t_us: int) -> list[bytes]:
        """``kind``'s state up to ``version`` is on disk (or, ``ok`` false, could not be written):
        the replies that waited for it, encoded."""
        out: list[M.MAVLink_message] = []
        if ok:
            self._durable_versions[kind] = max(self._durable_versions[kind], version)
        keep = []
        for entry in self._held:
            k, v, replies = entry
            if k != kind or v > version:
                keep.append(entry)
                continue
            out += replies if ok else [r for r in map(_failed, replies) if r is not None]
        self._held = keep
        return self.encode(out)

    def _on_offboard(self, msg, t_us: int) -> list:
        if msg.target_component not in (0, self.component_id):
            return []
        target = convert.offboard_target(msg)
        if target is not None:
            self.commander.on_offboard_target(t_us, target)
        return []

    def mission_checked(self, items: tuple[MissionItem, ...], reason: str | None, t_us: int,
                        planned=None) -> list[bytes]:
        """The verdict of the mission server's ``check`` on ``items`` (None: flyable, and
        ``planned`` is its plan): the final ACK, encoded, or held until the mission is on disk."""
        self._planned = planned
        replies = self.mission.checked(items, reason, t_us)
        self._planned = None
        if replies and reason is None and self._persist is not None \
                and self._durable_versions["mission"] < self.versions["mission"]:
            self._hold("mission", self.versions["mission"], replies)
            return []
        return self.encode(replies)

    def _mission_accepted(self, items: tuple[MissionItem, ...], t_us: int) -> None:
        self.commander.set_mission(items, t_us, self._planned)
        if self._on_mission is not None:
            self._on_mission(items)
        self.state_changed("mission")

    # ---------------------------------------------------------------- time
    def tick(self, t_us: int) -> list[bytes]:
        return self.tick_streams(t_us) + self.tick_services(t_us)

    def tick_streams(self, t_us: int) -> list[bytes]:
        """The telemetry streams due at ``t_us`` (the daemon runs this inside the simulation, at
        the observer's rate, so the rates hold in simulated time whatever the chunk length)."""
        return self.encode(self.streams.on_tick(t_us))

    def tick_services(self, t_us: int) -> list[bytes]:
        """Parameter list pacing, mission re-requests and the commander's events."""
        out = self.params.on_tick(t_us)
        out += self.mission.on_tick(t_us)
        out += self._events(t_us)
        return self.encode(out)

    def _events(self, t_us: int) -> list[Outgoing]:
        out: list[Outgoing] = []
        for ev in self.commander.drain_events():
            if isinstance(ev, StatusText):
                # one sanitising sink for every text that reaches a log, the link or a recording
                ev = dataclasses.replace(ev, text=convert.printable(ev.text, convert.STATUSTEXT_MAX))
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

    def encode(self, msgs: list) -> list[bytes]:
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


def _failed(reply):
    """What a reply becomes when the change it acknowledges could not be made durable."""
    if reply.get_type() == "MISSION_ACK" and reply.type == M.MAV_MISSION_ACCEPTED:
        return M.MAVLink_mission_ack_message(reply.target_system, reply.target_component, M.MAV_MISSION_ERROR,
                                             reply.mission_type)
    return None  # a parameter echo is withheld: the ground station asks again
