"""The MAVLink parameter service over ``quadsitl.params.ParamTable``.

PARAM_REQUEST_LIST streams every PARAM_VALUE (a bounded number per tick, so a list never
crowds out telemetry), PARAM_REQUEST_READ answers by name or by index, PARAM_SET checks type
and range and always echoes a PARAM_VALUE: the new value when accepted, the kept value when
refused (with a STATUSTEXT saying why). Integers are bytewise-encoded (PX4 convention,
announced by MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE).
"""

from __future__ import annotations

from collections.abc import Callable

from quadsitl.commander.state import Severity
from quadsitl.link import convert
from quadsitl.link.codec import M
from quadsitl.params import ParamError, ParamTable

PER_TICK = 25


class ParamService:
    def __init__(
        self,
        table: ParamTable,
        component_id: int,
        on_change: Callable[[str, float], None] | None = None,
        say: Callable[[Severity, str], None] | None = None,
    ) -> None:
        self.table = table
        self.component_id = component_id
        self.on_change = on_change
        self.say = say
        self._queue: list[int] = []

    def value_msg(self, index: int) -> M.MAVLink_message:
        spec = self.table.specs[index]
        wire = convert.param_to_wire(self.table.get(spec.name), spec.type)
        return M.MAVLink_param_value_message(spec.name.encode(), wire, int(spec.type), len(self.table), index)

    def _for_us(self, msg) -> bool:
        return msg.target_component in (0, self.component_id)

    def on_message(self, msg, t_us: int) -> list[M.MAVLink_message]:
        kind = msg.get_type()
        if kind == "PARAM_REQUEST_LIST":
            if self._for_us(msg):
                self._queue = list(range(len(self.table)))
            return []
        if kind == "PARAM_REQUEST_READ":
            if not self._for_us(msg):
                return []
            if msg.param_index >= 0:
                if msg.param_index < len(self.table):
                    return [self.value_msg(msg.param_index)]
                return []
            name = _name(msg.param_id)
            if name in self.table:
                return [self.value_msg(self.table.index_of(name))]
            return []
        if kind == "PARAM_SET":
            if not self._for_us(msg):
                return []
            name = _name(msg.param_id)
            if name not in self.table:
                if self.say:
                    self.say(Severity.WARNING, f"PARAM_SET: unknown parameter {name}")
                return []
            spec = self.table.spec(name)
            try:
                value = convert.param_from_wire(msg.param_value, msg.param_type, spec.type)
                before = self.table.get(name)
                stored = self.table.set(name, value)
                if stored != before and self.on_change:
                    try:
                        self.on_change(name, stored)  # may veto (e.g. a gain a controller refuses)
                    except ParamError:
                        self.table.set(name, before)
                        raise
            except ParamError as exc:
                if self.say:
                    self.say(Severity.WARNING, f"Param refused: {exc}")
            return [self.value_msg(self.table.index_of(name))]
        return []

    def on_tick(self, t_us: int) -> list[M.MAVLink_message]:
        if not self._queue:
            return []
        batch, self._queue = self._queue[:PER_TICK], self._queue[PER_TICK:]
        return [self.value_msg(i) for i in batch]


def _name(raw: str | bytes) -> str:
    """A peer's param_id (16 bytes, NUL-padded) as text safe to show: never its raw bytes."""
    if isinstance(raw, str):
        raw = raw.encode("latin-1", "replace")
    return convert.printable(raw.split(b"\x00", 1)[0], 16 * 4)
