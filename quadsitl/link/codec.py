"""MAVLink 2 framing: datagrams in, decoded messages out, and back — no I/O.

Wraps pymavlink's generated dialect (``pymavlink.dialects.v20.common``; never ``mavutil``).
Each UDP datagram is parsed on its own (the parser state is reset before every datagram), so a
truncated frame cannot swallow the next datagram. Everything that is not a well-formed
message for this vehicle is counted and dropped:

- ``garbage``   bytes that are not a MAVLink frame (bad start marker, bad incompat flags)
- ``bad_crc``   a frame whose checksum does not match
- ``truncated`` a frame shorter than its header says, or a datagram ending mid-frame
- ``unknown``   a well-formed frame of a message id the dialect does not know
- ``foreign``   a message targeted at another system (target_system ≠ ours and ≠ 0)
- ``echo``      our own messages coming back (a peer forwarding everything)
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from pymavlink.dialects.v20 import common as mavlink

# The dialect module: constants (mavlink.MAV_CMD_...) and message classes for the other link
# modules, so that the choice of dialect is made in exactly one place.
M = mavlink


@dataclass(slots=True)
class LinkStats:
    datagrams: int = 0
    messages: int = 0
    garbage: int = 0
    bad_crc: int = 0
    truncated: int = 0
    unknown: int = 0
    foreign: int = 0
    echo: int = 0
    sent: int = 0

    def dropped(self) -> int:
        return self.garbage + self.bad_crc + self.truncated + self.unknown + self.foreign + self.echo

    def as_dict(self) -> dict[str, int]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _classify(reason: str) -> str:
    r = reason.lower()
    if "crc" in r:
        return "bad_crc"
    if "length" in r or "unpack" in r or "bad message" in r:
        return "truncated"
    return "garbage"


class Codec:
    """Encoder and decoder for one vehicle identity (system id, component id)."""

    def __init__(self, system_id: int, component_id: int = 1) -> None:
        self.system_id = system_id
        self.component_id = component_id
        self.mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self.mav.robust_parsing = True
        self.stats = LinkStats()

    # ---------------------------------------------------------------- decode
    def _reset_parser(self) -> None:
        mav = self.mav
        mav.buf = bytearray()
        mav.buf_index = 0
        mav.expected_length = mavlink.HEADER_LEN_V1 + 2
        mav.have_prefix_error = False

    def decode(self, data: bytes) -> list[mavlink.MAVLink_message]:
        """All good messages for us in one datagram; everything else counted in ``stats``."""
        stats = self.stats
        stats.datagrams += 1
        self._reset_parser()
        try:
            msgs = self.mav.parse_buffer(data) or []
        except Exception:  # noqa: BLE001 - a malformed datagram must never escape the codec
            stats.garbage += 1
            self._reset_parser()
            return []
        if self.mav.buf_len() > 0:
            stats.truncated += 1  # the datagram ended inside a frame
        self._reset_parser()
        out = []
        for m in msgs:
            if isinstance(m, mavlink.MAVLink_bad_data):
                kind = _classify(str(getattr(m, "reason", "")))
                setattr(stats, kind, getattr(stats, kind) + 1)
                continue
            if isinstance(m, mavlink.MAVLink_unknown):
                stats.unknown += 1
                continue
            if m.get_srcSystem() == self.system_id and m.get_srcComponent() == self.component_id:
                stats.echo += 1
                continue
            target = getattr(m, "target_system", 0)
            if target not in (0, self.system_id):
                stats.foreign += 1
                continue
            stats.messages += 1
            out.append(m)
        return out

    # ---------------------------------------------------------------- encode
    def encode(self, msg: mavlink.MAVLink_message) -> bytes:
        mav = self.mav
        buf = msg.pack(mav)
        mav.seq = (mav.seq + 1) % 256
        self.stats.sent += 1
        return bytes(buf)
