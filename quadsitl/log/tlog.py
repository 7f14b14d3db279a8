"""Telemetry logs (``.tlog``) as MAVProxy writes them, and a reader.

Format: for each MAVLink message, an 8-byte big-endian unsigned timestamp in microseconds
since the Unix epoch, then the raw frame (MAVLink 1 or 2, signature included) — what
``mavlogdump.py``, MAVExplorer and ``mavutil.mavlink_connection(path)`` read.

The writer is built for the daemon's event loop: :meth:`TlogWriter.write` only appends the
stamped frame to an in-memory list under a lock (no syscall); a writer thread owned by the
writer drains that list to the file every ``flush_interval_s`` (or :meth:`flush` does it on
the caller's thread when ``thread=False``). :meth:`write_datagram` logs one record per frame
of a UDP datagram that carries several, as MAVProxy logs per message: the frames are found by
pymavlink's parser (``link.codec.parse_datagram``, the link's own), so what is logged is what
a MAVLink peer would parse.
"""

from __future__ import annotations

import struct
import threading
from collections.abc import Callable, Iterator
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from quadsitl.link.codec import M, new_parser, parse_datagram
from quadsitl.runtime.clock import unix_time_us

_STAMP = struct.Struct(">Q")
MAGIC_V1 = 0xFE
MAGIC_V2 = 0xFD


class TlogError(ValueError):
    """A .tlog that cannot be read (truncated record, not a tlog)."""


def frame_length(buf: bytes | bytearray | memoryview, start: int = 0) -> int | None:
    """Length of the MAVLink frame starting at ``start`` of a record (the reader's), or None if
    it is not a frame start or the header is incomplete."""
    if len(buf) - start < 3:
        return None
    magic = buf[start]
    if magic == MAGIC_V2:
        signed = buf[start + 2] & 0x01
        return 10 + buf[start + 1] + 2 + (13 if signed else 0)
    if magic == MAGIC_V1:
        return 6 + buf[start + 1] + 2
    return None


def split_frames(data: bytes | bytearray | memoryview, parser: Any = None) -> list[bytes]:
    """The MAVLink frames of a datagram, in order, as pymavlink's parser finds them (bytes that
    are no frame, frames with a bad checksum and a truncated trailing frame are left out)."""
    msgs, _ = parse_datagram(parser if parser is not None else new_parser(), bytes(data))
    return [bytes(m.get_msgbuf()) for m in msgs if not isinstance(m, M.MAVLink_bad_data)]


class TlogWriter:
    """Append-only ``.tlog`` writer; ``write`` never touches the disk on the caller's thread
    when ``thread=True`` (the default)."""

    def __init__(
        self,
        path: str | Path,
        *,
        thread: bool = True,
        flush_interval_s: float = 0.5,
        clock_us: Callable[[], int] = unix_time_us,
    ) -> None:
        self.path = Path(path)
        self._fh = self.path.open("wb", buffering=1 << 16)
        self._clock_us = clock_us
        self._pending: list[bytes] = []
        self._lock = threading.Lock()
        self._io_lock = threading.Lock()  # one writer of the file at a time
        self._stop = threading.Event()
        self.messages = 0
        self.bytes_written = 0
        self._thread: threading.Thread | None = None
        self.flush_interval_s = flush_interval_s
        self._parser: Any = None  # pymavlink's, for write_datagram (made on first use)
        if thread:
            self._thread = threading.Thread(target=self._run, name=f"tlog:{self.path.name}", daemon=True)
            self._thread.start()

    def write(self, frame: bytes | bytearray | memoryview, *, t_us: int | None = None) -> None:
        """Log one raw MAVLink frame (incoming or outgoing), stamped now unless ``t_us`` given."""
        stamp = self._clock_us() if t_us is None else t_us
        rec = _STAMP.pack(stamp) + bytes(frame)
        with self._lock:
            self._pending.append(rec)
            self.messages += 1

    def write_datagram(self, data: bytes | bytearray | memoryview, *, t_us: int | None = None) -> int:
        """Log every complete frame in a datagram; returns how many were logged."""
        if self._parser is None:
            self._parser = new_parser()
        frames = split_frames(data, self._parser)
        stamp = self._clock_us() if t_us is None else t_us
        for f in frames:
            self.write(f, t_us=stamp)
        return len(frames)

    def flush(self) -> None:
        """Write what is pending to the file and flush the file's buffer."""
        with self._lock:
            pending, self._pending = self._pending, []
        with self._io_lock:
            if self._fh.closed:
                return
            if pending:
                blob = b"".join(pending)
                self._fh.write(blob)
                self.bytes_written += len(blob)
            self._fh.flush()

    def close(self) -> None:
        self._stop.set()
        if self._thread is not None:
            self._thread.join(timeout=5.0)
            self._thread = None
        self.flush()
        with self._io_lock:
            self._fh.close()

    def __enter__(self) -> TlogWriter:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    def _run(self) -> None:
        while not self._stop.wait(self.flush_interval_s):
            self.flush()


# ------------------------------------------------------------------------------- reading


@dataclass(frozen=True, slots=True, kw_only=True)
class TlogRecord:
    t_us: int  # the record's timestamp (µs since the epoch, as written)
    frame: bytes  # the raw MAVLink frame


def iter_records(path: str | Path) -> Iterator[TlogRecord]:
    """The raw records of a ``.tlog``; raises :class:`TlogError` on a truncated record."""
    data = Path(path).read_bytes()
    i, n = 0, len(data)
    while i < n:
        if n - i < _STAMP.size + 3:
            raise TlogError(f"{path}: truncated record at byte {i}")
        (t_us,) = _STAMP.unpack_from(data, i)
        length = frame_length(data, i + _STAMP.size)
        if length is None:
            raise TlogError(f"{path}: no MAVLink frame after the timestamp at byte {i}")
        end = i + _STAMP.size + length
        if end > n:
            raise TlogError(f"{path}: truncated frame at byte {i}")
        yield TlogRecord(t_us=t_us, frame=data[i + _STAMP.size : end])
        i = end


def read_tlog(path: str | Path, *, dialect: Any = None) -> Iterator[tuple[int, Any]]:
    """Decoded messages ``(t_us, msg)`` of a ``.tlog`` (pymavlink's generated codec; frames
    that do not decode — bad CRC, unknown id — are skipped)."""
    if dialect is None:
        from pymavlink.dialects.v20 import common as dialect
    mav = dialect.MAVLink(None)
    mav.robust_parsing = True
    for rec in iter_records(path):
        try:
            msg = mav.decode(bytearray(rec.frame))
        except Exception:  # noqa: BLE001, S112 - pymavlink raises bare MAVError / struct.error on bad frames: skipped, as documented
            continue
        yield rec.t_us, msg
