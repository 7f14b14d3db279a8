"""MAVLink 2 frames of the hot telemetry messages from plain field values, through struct
layouts precompiled once per message type: no pymavlink message object per frame.

The frame is byte for byte what pymavlink's encoder (``MAVLink_message.pack``) makes of the
same values — header, payload with its trailing zero bytes cut (MAVLink 2 truncation, at
least one byte kept), CRC-16/MCRF4XX over header and payload plus the message's CRC_EXTRA,
and, on a signing link, link id, 48-bit timestamp and the SHA-256 signature.
``tests/quadsitl/link/test_fastpack.py`` checks that over seeded random values of every
layout, signed frames included. Decoding stays pymavlink's.

Values are given in the order of the message's constructor (``fieldnames``; arrays as
sequences); the layout reorders them into the wire order (``ordered_fieldnames``, largest
types first). Out-of-range values raise ``struct.error`` as pymavlink's encoder does.
"""

from __future__ import annotations

import inspect
import struct
from collections.abc import Sequence
from operator import itemgetter

from quadsitl.link.codec import M
from quadsitl.link.signing import IFLAG_SIGNED, signature

_HEADER = struct.Struct("<BBBBBBHB")  # after the 0xFD marker: len, incompat, compat, seq, sys, comp, id (24 bit)
_CRC = struct.Struct("<H")
_SIGN_HEAD = struct.Struct("<BQ")  # link id, timestamp (the first 6 of its 8 bytes go out)
_MAGIC_V2 = b"\xfd"

if getattr(M, "mcrf4xx", None) is not None:  # fastcrc, what pymavlink itself uses when present
    _crc16 = M.mcrf4xx
else:  # pragma: no cover - pymavlink's own pure-Python fallback
    def _crc16(data: bytes) -> int:
        return M.x25crc(data).crc


class Layout:
    """One message type's frame: ``frame(values, seq, system_id, component_id)``."""

    __slots__ = ("msg_id", "name", "_payload", "_extra", "_id_lo", "_id_hi", "_wire", "_arrays", "_defaults")

    def __init__(self, cls: type[M.MAVLink_message]) -> None:
        self.msg_id: int = cls.id
        self.name: str = cls.msgname
        self._payload = struct.Struct(cls.unpacker.format)
        self._extra = bytes((cls.crc_extra,))
        self._id_lo, self._id_hi = cls.id & 0xFFFF, cls.id >> 16
        names = list(cls.fieldnames)
        # the constructor's defaults (the extension fields a caller may leave out)
        params = list(inspect.signature(cls.__init__).parameters.values())[1:]
        self._defaults = tuple(p.default for p in params)
        order = [names.index(f) for f in cls.ordered_fieldnames]
        array_len = dict(zip(cls.ordered_fieldnames, cls.array_lengths, strict=True))
        types = dict(zip(cls.fieldnames, cls.fieldtypes, strict=True))
        # numeric arrays are flattened element by element; char arrays travel as one bytes value
        self._arrays = tuple((i, array_len[f] if types[f] != "char" else 0)
                             for i, f in zip(order, cls.ordered_fieldnames, strict=True))
        flat = all(n == 0 for _, n in self._arrays)
        self._wire = itemgetter(*order) if flat and len(order) > 1 else None

    def _wire_values(self, values: Sequence) -> tuple:
        if self._wire is not None:
            return self._wire(values)
        out: list = []
        for i, n in self._arrays:
            if n:
                out.extend(values[i][:n])
            else:
                out.append(values[i])
        return tuple(out)

    def frame(self, values: Sequence, seq: int, system_id: int, component_id: int,
              signing: tuple[bytes, int, int] | None = None) -> bytes:
        """The frame of ``values``; ``signing`` is (key, link id, timestamp) on a signing link."""
        if len(values) < len(self._defaults):
            values = (*values, *self._defaults[len(values):])
        payload = self._payload.pack(*self._wire_values(values))
        n = len(payload.rstrip(b"\0")) or 1
        header = _HEADER.pack(n, IFLAG_SIGNED if signing else 0, 0, seq, system_id, component_id,
                              self._id_lo, self._id_hi)
        body = header + payload[:n]
        buf = _MAGIC_V2 + body + _CRC.pack(_crc16(body + self._extra))
        if signing is None:
            return buf
        key, link_id, timestamp = signing
        buf += _SIGN_HEAD.pack(link_id, timestamp)[:7]
        return buf + signature(key, buf)


class Packed:
    """A message as its layout and values, for ``Codec.encode`` (what a stream builder returns
    for a hot message instead of a pymavlink object)."""

    __slots__ = ("layout", "values")

    def __init__(self, layout: Layout, values: tuple) -> None:
        self.layout = layout
        self.values = values

    def get_type(self) -> str:
        return self.layout.name

    def message(self) -> M.MAVLink_message:
        """The pymavlink object of the same values (tests, logs)."""
        return HOT_CLASSES[self.layout.msg_id](*self.values)


# The messages telemetry sends many times per simulated second (and SIM_STATE, when asked for).
HOT_CLASSES: dict[int, type[M.MAVLink_message]] = {cls.id: cls for cls in (
    M.MAVLink_heartbeat_message, M.MAVLink_sys_status_message, M.MAVLink_attitude_message,
    M.MAVLink_attitude_quaternion_message, M.MAVLink_local_position_ned_message,
    M.MAVLink_global_position_int_message, M.MAVLink_gps_raw_int_message,
    M.MAVLink_extended_sys_state_message, M.MAVLink_mission_current_message,
    M.MAVLink_position_target_local_ned_message, M.MAVLink_named_value_float_message,
    M.MAVLink_named_value_int_message, M.MAVLink_battery_status_message, M.MAVLink_sim_state_message,
)}
LAYOUTS: dict[int, Layout] = {mid: Layout(cls) for mid, cls in HOT_CLASSES.items()}


def packed(msg_id: int, values: tuple) -> Packed:
    return Packed(LAYOUTS[msg_id], values)
