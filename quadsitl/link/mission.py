"""The mission server (MAVLink mission protocol, vehicle side) as a sans-I/O state machine.

Upload: MISSION_COUNT → MISSION_REQUEST_INT for each seq in turn, *targeted at the uploader*
→ MISSION_ITEM_INT or MISSION_ITEM (float) → final MISSION_ACK (repeated if the uploader,
not having received it, sends the last item again). A request is repeated every
250 ms of the peer's time (scaled to simulated time by ``time_scale``), PX4's retry period,
and the transfer is cancelled after 5 s without progress (PX4's mission protocol timeout: 20
tries), so a link losing 30 % of its datagrams each way still completes (a try fails with
p = 0.51; 20 in a row with p ≈ 1e-6).

A transfer in progress belongs to its uploader (system, component): another peer's
MISSION_COUNT meanwhile gets MAV_MISSION_DENIED and a STATUSTEXT saying whose upload it is and
for how long at most — only for as long as that upload makes progress, never beyond its
timeout. Only an item the transfer needs (progress) restarts the timeout; repeated COUNTs
and duplicates do not.
Every item goes through ``mission.mavlink_items.item_from_wire``; the first bad one ends the
transfer with its precise MISSION_ACK result and the stored mission is left as it was. The
new mission replaces the old one only when complete (``on_accept``).

Download is stateless: MISSION_REQUEST_LIST → MISSION_COUNT, and each MISSION_REQUEST_INT /
MISSION_REQUEST is answered by itself, so pipelined and out-of-order requests just work and
no final ACK is required. MISSION_CLEAR_ALL, MISSION_SET_CURRENT and a count of 0 are
answered. Only mission_type MISSION is stored; fence and rally lists are empty (and uploads
of them UNSUPPORTED), as AUTOPILOT_VERSION does not announce them.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field

from mission.mavlink_items import (
    GLOBAL_FRAMES,
    Frame,
    MissionItem,
    MissionItemError,
    MissionResult,
    item_from_wire,
    item_to_wire,
    validate_items,
)
from quadsitl.commander.state import Severity
from quadsitl.link.codec import M

MAX_ITEMS = 2000
RETRY_S = 0.25
MAX_RETRIES = 20

_ITEM_FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2",
                "param3", "param4", "x", "y", "z", "mission_type")


@dataclass(slots=True)
class _Upload:
    peer: tuple[int, int]
    count: int
    items: list[MissionItem] = field(default_factory=list)
    last_request_us: int = 0
    retries: int = 0


class MissionServer:
    def __init__(
        self,
        on_accept: Callable[[tuple[MissionItem, ...], int], None],
        on_set_current: Callable[[int, int], bool],
        time_scale: Callable[[], float],
        say: Callable[[Severity, str], None],
        component_id: int = 1,
    ) -> None:
        self.items: tuple[MissionItem, ...] = ()
        self.on_accept = on_accept
        self.on_set_current = on_set_current
        self.time_scale = time_scale
        self.say = say
        self.component_id = component_id
        self.upload: _Upload | None = None
        # (uploader, count, result) of the last upload: its final ACK again if the last item comes again
        self._completed: tuple[tuple[int, int], int, int] | None = None
        # Set by the daemon: ``check(items, t_us)`` starts the check that the mission can be
        # flown (planned in a worker); ``checked`` gives its verdict, and only then is the
        # upload acknowledged. None: accepted as soon as every item is valid.
        self.check: Callable[[tuple[MissionItem, ...], int], None] | None = None
        self.checking: tuple[tuple[int, int], tuple[MissionItem, ...]] | None = None
        self.transfers_ok = 0
        self.transfers_failed = 0

    # ---------------------------------------------------------------- helpers
    def _ack(self, peer: tuple[int, int], result: int, mission_type: int = 0) -> M.MAVLink_message:
        return M.MAVLink_mission_ack_message(peer[0], peer[1], int(result), mission_type)

    def _request(self, t_us: int) -> M.MAVLink_message:
        up = self.upload
        assert up is not None
        up.last_request_us = t_us
        return M.MAVLink_mission_request_int_message(up.peer[0], up.peer[1], len(up.items), 0)

    def _fail(self, result: int, reason: str) -> list[M.MAVLink_message]:
        up = self.upload
        assert up is not None
        self.upload = None
        self.transfers_failed += 1
        self.say(Severity.WARNING, f"Mission upload refused: {reason}")
        return [self._ack(up.peer, result)]

    # ---------------------------------------------------------------- input
    def on_message(self, msg, t_us: int) -> list[M.MAVLink_message]:
        kind = msg.get_type()
        handler = _HANDLERS.get(kind)
        if handler is None:
            return []
        if getattr(msg, "target_component", 0) not in (0, self.component_id):
            return []
        peer = (msg.get_srcSystem(), msg.get_srcComponent())
        return handler(self, msg, peer, t_us)

    def _on_count(self, msg, peer, t_us) -> list:
        if msg.mission_type != 0:
            return [self._ack(peer, MissionResult.UNSUPPORTED, msg.mission_type)]
        up = self.upload
        if up is None and self.checking is not None and self.checking[0] != peer:
            self.say(Severity.WARNING, f"Mission upload refused: the upload from {self.checking[0][0]}/"
                                       f"{self.checking[0][1]} is being checked")
            return [self._ack(peer, MissionResult.DENIED)]
        if up is not None and up.peer != peer:
            left_s = (MAX_RETRIES - up.retries + 1) * RETRY_S
            self.say(Severity.WARNING, f"Mission upload refused: upload from {up.peer[0]}/{up.peer[1]} in "
                                       f"progress (item {len(up.items)}/{up.count}); free within {left_s:.2g} s "
                                       "without progress")
            return [self._ack(peer, MissionResult.DENIED)]
        if msg.count > MAX_ITEMS:
            self.upload = None
            self.say(Severity.WARNING, f"Mission upload refused: {msg.count} items > {MAX_ITEMS}")
            return [self._ack(peer, MissionResult.NO_SPACE)]
        self._completed = None
        self.checking = None  # the uploader starts again: its previous upload's check is void
        if msg.count == 0:
            self.upload = None
            self._store((), t_us)
            return [self._ack(peer, MissionResult.ACCEPTED)]
        up = self.upload
        if up is not None and up.count == msg.count and not up.items:
            return [self._request(t_us)]  # a repeated COUNT: repeat the request
        self.upload = _Upload(peer=peer, count=msg.count)
        return [self._request(t_us)]

    def _on_item(self, msg, peer, t_us) -> list:
        up = self.upload
        done = self._completed
        if up is None and done is not None and done[:2] == (peer, msg.seq + 1) and msg.mission_type == 0:
            # the last item again: our final ACK was lost, say it again (mission protocol)
            return [self._ack(peer, done[2])]
        # (the last item again while the mission is being checked: the ACK comes with the verdict)
        if up is None or up.peer != peer or msg.mission_type != 0:
            return []
        expected = len(up.items)
        if msg.seq != expected:
            if msg.seq > expected:
                return [self._request(t_us)]  # skipped one: ask again for the one we need
            return []  # a duplicate of an item we already have
        fields = {name: getattr(msg, name) for name in _ITEM_FIELDS}
        try:
            item = item_from_wire(**fields, int_encoded=msg.get_type() == "MISSION_ITEM_INT")
        except MissionItemError as exc:
            return self._fail(exc.result, str(exc))
        except (TypeError, ValueError, OverflowError) as exc:
            return self._fail(MissionResult.ERROR, f"item {msg.seq}: {exc}")
        up.items.append(item)
        up.retries = 0
        if len(up.items) < up.count:
            return [self._request(t_us)]
        items = tuple(up.items)
        try:
            validate_items(items)
        except MissionItemError as exc:
            return self._fail(exc.result, str(exc))
        self.upload = None
        if self.check is not None:
            self.checking = (peer, items)
            self.check(items, t_us)
            return []
        return self._accept(peer, items, t_us)

    def _accept(self, peer: tuple[int, int], items: tuple[MissionItem, ...], t_us: int) -> list:
        self.transfers_ok += 1
        self._completed = (peer, len(items), MissionResult.ACCEPTED)
        self._store(items, t_us)
        return [self._ack(peer, MissionResult.ACCEPTED)]

    def checked(self, items: tuple[MissionItem, ...], reason: str | None, t_us: int) -> list[M.MAVLink_message]:
        """The verdict on ``items`` (None: flyable): the final ACK, and the mission stored if
        accepted; refused, the stored mission stays as it was. A verdict on an upload that
        was superseded meanwhile is ignored."""
        pending = self.checking
        if pending is None or pending[1] is not items:
            return []
        self.checking = None
        peer = pending[0]
        if reason is None:
            return self._accept(peer, items, t_us)
        self.transfers_failed += 1
        self._completed = (peer, len(items), MissionResult.INVALID)
        self.say(Severity.WARNING, f"Mission upload refused: {reason}; the previous mission is kept")
        return [self._ack(peer, MissionResult.INVALID)]

    def _store(self, items: tuple[MissionItem, ...], t_us: int) -> None:
        self.items = items
        self.on_accept(items, t_us)

    def _on_ack(self, msg, peer, t_us) -> list:
        up = self.upload
        if up is not None and up.peer == peer and msg.type != MissionResult.ACCEPTED:
            self.upload = None  # the uploader cancelled
            self.transfers_failed += 1
        return []

    def _on_request_list(self, msg, peer, t_us) -> list:
        n = len(self.items) if msg.mission_type == 0 else 0
        return [M.MAVLink_mission_count_message(peer[0], peer[1], n, msg.mission_type)]

    def _on_request(self, msg, peer, t_us) -> list:
        if msg.mission_type != 0 or not 0 <= msg.seq < len(self.items):
            return [self._ack(peer, MissionResult.INVALID_SEQUENCE, msg.mission_type)]
        wire = item_to_wire(self.items[msg.seq])
        if msg.get_type() == "MISSION_REQUEST_INT":
            return [M.MAVLink_mission_item_int_message(peer[0], peer[1], **wire)]
        x, y = _float_xy(self.items[msg.seq])
        wire["x"], wire["y"] = x, y
        return [M.MAVLink_mission_item_message(peer[0], peer[1], **wire)]

    def _on_clear(self, msg, peer, t_us) -> list:
        if msg.mission_type != 0:
            return [self._ack(peer, MissionResult.ACCEPTED, msg.mission_type)]
        self.upload = None
        self.checking = None
        self._store((), t_us)
        return [self._ack(peer, MissionResult.ACCEPTED)]

    def _on_set_current(self, msg, peer, t_us) -> list:
        if not self.on_set_current(msg.seq, t_us):
            self.say(Severity.WARNING, f"Mission item {msg.seq} does not exist")
        return []  # the next MISSION_CURRENT tells the result

    # ---------------------------------------------------------------- time
    def on_tick(self, t_us: int) -> list[M.MAVLink_message]:
        up = self.upload
        if up is None:
            return []
        if t_us - up.last_request_us < RETRY_S * 1e6 * max(self.time_scale(), 1e-3):
            return []
        up.retries += 1
        if up.retries > MAX_RETRIES:
            return self._fail(MissionResult.OPERATION_CANCELLED, f"no item {len(up.items)} after {MAX_RETRIES} requests")
        return [self._request(t_us)]


def _float_xy(item: MissionItem) -> tuple[float, float]:
    if item.frame in GLOBAL_FRAMES:
        return item.x * 1e-7, item.y * 1e-7
    if item.frame == Frame.LOCAL_NED:
        return item.x * 1e-4, item.y * 1e-4
    return float(item.x), float(item.y)


_HANDLERS = {
    "MISSION_COUNT": MissionServer._on_count,
    "MISSION_ITEM_INT": MissionServer._on_item,
    "MISSION_ITEM": MissionServer._on_item,
    "MISSION_ACK": MissionServer._on_ack,
    "MISSION_REQUEST_LIST": MissionServer._on_request_list,
    "MISSION_REQUEST_INT": MissionServer._on_request,
    "MISSION_REQUEST": MissionServer._on_request,
    "MISSION_CLEAR_ALL": MissionServer._on_clear,
    "MISSION_SET_CURRENT": MissionServer._on_set_current,
}
