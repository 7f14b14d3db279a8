"""MAVLink 2 message signing (mavlink.io, "Message signing"), checked here, sans-I/O.

A signed frame carries 13 more bytes after its CRC: ``link_id`` (1), ``timestamp`` (6, little
endian, units of 10 µs since 2015-01-01 00:00 UTC) and ``signature`` (6): the first 48 bits of
SHA-256(secret_key ‖ header ‖ payload ‖ crc ‖ link_id ‖ timestamp). The incompat flag 0x01 says
a frame is signed.

``Verifier.check`` decides, per frame, in this order: unsigned (no flag); bad signature (the
hash does not match: nothing of it is believed, not even its timestamp, so a forged frame
cannot move a stream's window); replayed (a timestamp not above the last one accepted on the
same *stream* — link id, system id, component id); stale (a new stream more than a minute
behind our clock, as the spec says, or anything at or below ``floor``). ``floor`` is where
the window stood at start-up: the highest timestamp persisted by the last run, and the wall
clock at boot, so no frame signed before a restart is accepted after it.

Checking is our own (pymavlink's checker records a frame's timestamp before it verifies the
signature, so one forged frame with a far-future timestamp would lock a stream out); the
outgoing signature is pymavlink's (``MAVLink.signing``) with our timestamps (``next_timestamp``).
"""

from __future__ import annotations

import enum
import hashlib
import os
import secrets
from collections.abc import Callable
from pathlib import Path

EPOCH_2015_UNIX_S = 1_420_070_400
SIGNATURE_LEN = 13
IFLAG_SIGNED = 0x01
_MINUTE_TS = 60 * 100_000  # one minute in 10 µs units
MAX_STREAMS = 256
KEY_LEN = 32


class SigningKeyError(ValueError):
    pass


class Verdict(enum.IntEnum):
    UNSIGNED = 0
    GOOD = 1
    BAD_SIGNATURE = 2
    REPLAYED = 3
    STALE = 4


def timestamp_from_unix(unix_s: float) -> int:
    """MAVLink signing timestamp (10 µs since 2015-01-01) of a Unix time."""
    return max(0, int((unix_s - EPOCH_2015_UNIX_S) * 100_000))


def signature(key: bytes, signed_part: bytes) -> bytes:
    """The 6-byte signature of a frame's bytes up to and including its timestamp."""
    return hashlib.sha256(key + signed_part).digest()[:6]


def load_key(path: str | Path) -> bytes:
    """The 32-byte secret of a key file (64 hex characters); a clear error otherwise."""
    path = Path(path)
    try:
        text = path.read_text(encoding="ascii").strip()
    except FileNotFoundError:
        raise SigningKeyError(f"signing key file {path} does not exist (create one with: quadsitl key new {path})") from None
    except (OSError, UnicodeDecodeError) as exc:
        raise SigningKeyError(f"signing key file {path}: unreadable ({exc})") from None
    try:
        key = bytes.fromhex(text)
    except ValueError:
        key = b""
    if len(key) != KEY_LEN:
        raise SigningKeyError(f"signing key file {path}: expected {2 * KEY_LEN} hex characters (a 32-byte key)")
    if not any(key):
        raise SigningKeyError(f"signing key file {path}: an all-zero key means 'no signing' in MAVLink")
    return key


def write_key(path: str | Path, key: bytes, *, exclusive: bool) -> None:
    """Write a key file, mode 0600 from its creation (never readable by others, not even briefly)."""
    path = Path(path)
    if exclusive:
        fd = os.open(path, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
        with os.fdopen(fd, "w", encoding="ascii") as fh:
            fh.write(key.hex() + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        return
    tmp = path.with_name(f".{path.name}.{secrets.token_hex(4)}.tmp")
    fd = os.open(tmp, os.O_WRONLY | os.O_CREAT | os.O_EXCL, 0o600)
    try:
        with os.fdopen(fd, "w", encoding="ascii") as fh:
            fh.write(key.hex() + "\n")
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        tmp.unlink(missing_ok=True)
        raise


def new_key_file(path: str | Path) -> bytes:
    key = secrets.token_bytes(KEY_LEN)
    write_key(path, key, exclusive=True)
    return key


Stream = tuple[int, int, int]  # link id, system id, component id


class Verifier:
    """The signing state of one vehicle: the key, our timestamp, each stream's window."""

    def __init__(self, key: bytes, clock_unix_s: Callable[[], float], *, link_id: int = 0,
                 streams: dict[Stream, int] | None = None, floor: int = 0) -> None:
        if len(key) != KEY_LEN:
            raise SigningKeyError("a MAVLink signing key is 32 bytes")
        self.key = key
        self.clock_unix_s = clock_unix_s
        self.link_id = link_id
        self.streams: dict[Stream, int] = dict(streams or {})
        self.floor = max(floor, timestamp_from_unix(clock_unix_s()))
        self.timestamp = self.floor  # the last one we used or accepted
        self.counts = {v: 0 for v in Verdict}
        self.changed = False  # the streams moved since the last save
        self.new_stream = False  # a stream appeared since the last save (saved promptly)

    def now(self) -> int:
        return max(self.timestamp, timestamp_from_unix(self.clock_unix_s()))

    def check(self, frame: bytes | bytearray, system: int, component: int) -> Verdict:
        v = self._check(frame, system, component)
        self.counts[v] += 1
        return v

    def _check(self, frame: bytes | bytearray, system: int, component: int) -> Verdict:
        if len(frame) < 12 + SIGNATURE_LEN or frame[0] != 0xFD or not frame[2] & IFLAG_SIGNED:
            return Verdict.UNSIGNED
        if signature(self.key, bytes(frame[:-6])) != bytes(frame[-6:]):
            return Verdict.BAD_SIGNATURE
        link_id = frame[-13]
        ts = int.from_bytes(frame[-12:-6], "little")
        stream = (link_id, system, component)
        last = self.streams.get(stream)
        if last is not None:
            if ts <= last:
                return Verdict.REPLAYED
        elif ts + _MINUTE_TS < self.now():
            return Verdict.STALE
        if ts <= self.floor:
            return Verdict.STALE
        if last is None:
            self.new_stream = True
            if len(self.streams) >= MAX_STREAMS:
                del self.streams[min(self.streams, key=self.streams.__getitem__)]
        self.streams[stream] = ts
        self.timestamp = max(self.timestamp, ts)
        self.changed = True
        return Verdict.GOOD

    def next_timestamp(self) -> int:
        """Our timestamp for the next frame sent: above every one used or accepted so far."""
        self.timestamp = max(self.timestamp + 1, timestamp_from_unix(self.clock_unix_s()))
        return self.timestamp

    # ---------------------------------------------------------------- persistence
    def to_mapping(self) -> dict:
        return {"timestamp": self.timestamp,
                "streams": [[s[0], s[1], s[2], ts] for s, ts in sorted(self.streams.items())]}

    @staticmethod
    def from_mapping(data: object) -> tuple[dict[Stream, int], int]:
        """(streams, highest timestamp) from ``to_mapping`` output; ValueError if malformed."""
        if not isinstance(data, dict):
            raise ValueError("not a mapping")
        top = data.get("timestamp", 0)
        rows = data.get("streams", [])
        if not isinstance(top, int) or not isinstance(rows, list):
            raise ValueError("'timestamp' must be an integer and 'streams' a list")
        streams: dict[Stream, int] = {}
        for row in rows[:MAX_STREAMS]:
            if not (isinstance(row, list) and len(row) == 4 and all(isinstance(x, int) and x >= 0 for x in row)):
                raise ValueError(f"bad stream entry {row!r:.60}")
            streams[(row[0], row[1], row[2])] = row[3]
        return streams, max([top, *streams.values()])
