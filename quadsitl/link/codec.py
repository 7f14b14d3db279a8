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
- ``bad_signature`` / ``replayed``  with a signing key: a signed frame whose signature does not
  match, or whose timestamp is replayed or stale (``quadsitl.link.signing``)

Every message handed on carries ``msg._verdict`` (a ``signing.Verdict``: GOOD only when signed
with our key). ``last_valid`` / ``last_signed`` tell what the last datagram held: frames that
passed their CRC check (what admits a peer at all), and frames signed with our key.
With a key, everything sent is signed (pymavlink's signing, our timestamps).
"""

from __future__ import annotations

from dataclasses import dataclass, fields

from pymavlink.dialects.v20 import common as mavlink

from quadsitl.link.signing import Verdict, Verifier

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
    bad_signature: int = 0
    replayed: int = 0
    unsigned_dropped: int = 0  # a change (or, with --signing-required all, anything) not signed
    sent: int = 0

    def dropped(self) -> int:
        return (self.garbage + self.bad_crc + self.truncated + self.unknown + self.foreign + self.echo
                + self.bad_signature + self.replayed + self.unsigned_dropped)

    def as_dict(self) -> dict[str, int]:
        return {f.name: getattr(self, f.name) for f in fields(self)}


def new_parser(system_id: int = 0, component_id: int = 0) -> mavlink.MAVLink:
    """pymavlink's parser, robust: bad bytes come back as ``MAVLink_bad_data``, not raised."""
    mav = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
    mav.robust_parsing = True
    return mav


def _reset_parser(mav: mavlink.MAVLink) -> None:
    mav.buf = bytearray()
    mav.buf_index = 0
    mav.expected_length = mavlink.HEADER_LEN_V1 + 2
    mav.have_prefix_error = False


def parse_datagram(mav: mavlink.MAVLink, data: bytes) -> tuple[list[mavlink.MAVLink_message], bool]:
    """Every frame of one datagram through pymavlink's parser, on its own (the parser's state
    reset before and after, so a truncated frame cannot swallow the next datagram): the
    messages, bad data included, and whether the datagram ended inside a frame."""
    _reset_parser(mav)
    try:
        msgs = mav.parse_buffer(data) or []
        truncated = mav.buf_len() > 0
    finally:
        _reset_parser(mav)
    return msgs, truncated


def _classify(reason: str) -> str:
    r = reason.lower()
    if "crc" in r:
        return "bad_crc"
    if "length" in r or "unpack" in r or "bad message" in r:
        return "truncated"
    return "garbage"


class Codec:
    """Encoder and decoder for one vehicle identity (system id, component id)."""

    def __init__(self, system_id: int, component_id: int = 1, verifier: Verifier | None = None) -> None:
        self.system_id = system_id
        self.component_id = component_id
        # decoding never checks signatures itself (``verifier`` does); encoding signs with the key
        self.mav = new_parser(system_id, component_id)
        self.tx = mavlink.MAVLink(None, srcSystem=system_id, srcComponent=component_id)
        self.verifier = verifier
        self.set_key(verifier.key if verifier else None)
        self.stats = LinkStats()
        self.last_valid = 0
        self.last_signed = 0

    def set_key(self, key: bytes | None) -> None:
        sig = self.tx.signing
        sig.secret_key = key
        sig.sign_outgoing = key is not None
        if self.verifier is not None:
            sig.link_id = self.verifier.link_id
            if key is not None:
                self.verifier.key = key

    # ---------------------------------------------------------------- decode
    def decode(self, data: bytes) -> list[mavlink.MAVLink_message]:
        """All good messages for us in one datagram; everything else counted in ``stats``."""
        stats = self.stats
        stats.datagrams += 1
        self.last_valid = self.last_signed = 0
        try:
            msgs, truncated = parse_datagram(self.mav, data)
        except Exception:  # noqa: BLE001 - a malformed datagram must never escape the codec
            stats.garbage += 1
            return []
        if truncated:
            stats.truncated += 1  # the datagram ended inside a frame
        out = []
        valid = signed = 0
        verifier = self.verifier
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
            valid += 1
            target = getattr(m, "target_system", 0)
            if target not in (0, self.system_id):
                stats.foreign += 1
                continue
            verdict = Verdict.UNSIGNED
            if verifier is not None:
                verdict = verifier.check(m._msgbuf, m.get_srcSystem(), m.get_srcComponent())
                if verdict is Verdict.BAD_SIGNATURE:
                    stats.bad_signature += 1
                    continue
                if verdict is not Verdict.UNSIGNED and verdict is not Verdict.GOOD:
                    stats.replayed += 1
                    continue
                signed += verdict is Verdict.GOOD
            m._verdict = verdict
            stats.messages += 1
            out.append(m)
        self.last_valid, self.last_signed = valid, signed
        return out

    # ---------------------------------------------------------------- encode
    def encode(self, msg) -> bytes:
        """One frame: a pymavlink message through its own encoder, a ``fastpack.Packed`` (the hot
        telemetry) through its precompiled layout — the same bytes either way."""
        mav = self.tx
        sig = mav.signing
        if sig.sign_outgoing:
            assert self.verifier is not None  # a key comes with its verifier (see set_key's callers)
            sig.timestamp = self.verifier.next_timestamp()
        layout = getattr(msg, "layout", None)
        if layout is not None:
            signing = (sig.secret_key, sig.link_id, sig.timestamp) if sig.sign_outgoing else None
            buf = layout.frame(msg.values, mav.seq, self.system_id, self.component_id, signing)
        else:
            buf = msg.pack(mav)
        mav.seq = (mav.seq + 1) % 256
        self.stats.sent += 1
        return bytes(buf)
