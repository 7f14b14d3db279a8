"""A seeded MAVLink fuzzer: hostile datagrams for the link's tests and ``bench/bench_fuzz_link.py``.

``FrameFuzzer(seed, target_system).datagram()`` returns ``(kind, bytes)``. Most are frames with
a valid CRC of any message of the common dialect (all of its ~220), every field random:
integers drawn from their type's edge values (0, ±1, min, max, max−1, the sign bit) or
uniformly, floats from NaN, ±inf, ±0, ±1e30, denormals or a wide normal, strings of any bytes
(control and escape bytes included) or a real parameter name, ``command`` any MAV_CMD, targets
mostly this vehicle (and component 0, 1 or anything), from random sources. The rest are
malformed: signed with a wrong key, MAVLink 1, several frames in one datagram, a flipped byte,
cut short, random bytes, empty, and oversized datagrams (up to 64 kB). Same seed, same
sequence. Pure: no I/O, no clock.
"""

from __future__ import annotations

import math
import random
import struct

from pymavlink.dialects.v20 import common as M

from quadsitl.params import PARAMS

_FMT = {"uint8_t": "B", "int8_t": "b", "uint16_t": "H", "int16_t": "h", "uint32_t": "I", "int32_t": "i",
        "uint64_t": "Q", "int64_t": "q", "float": "f", "double": "d", "char": "c"}
_BITS = {"B": 8, "b": 8, "H": 16, "h": 16, "I": 32, "i": 32, "Q": 64, "q": 64}
_FLOATS = (math.nan, math.inf, -math.inf, 0.0, -0.0, 1.0, -1.0, 1e30, -1e30, 1e-45, 3.4e38, 21196.0)
_NAMES = tuple(p.name.encode() for p in PARAMS)
_COMMANDS = tuple(sorted(M.enums["MAV_CMD"]))
MESSAGES = tuple(sorted((cls for cls in M.mavlink_map.values()), key=lambda c: c.id))

# kind → weight (per cent)
KINDS = {"valid": 70, "badsig": 5, "v1": 3, "multi": 3, "bitflip": 6, "truncated": 5, "garbage": 5,
         "oversized": 2, "empty": 1}


def _edges(fmt: str) -> tuple[int, ...]:
    bits = _BITS[fmt]
    if fmt.islower():
        lo, hi = -(2 ** (bits - 1)), 2 ** (bits - 1) - 1
        return (lo, lo + 1, -1, 0, 1, hi - 1, hi)
    return (0, 1, 2 ** (bits - 1), 2**bits - 2, 2**bits - 1)


_EDGES = {f: _edges(f) for f in _BITS}


class FrameFuzzer:
    def __init__(self, seed: int, target_system: int, messages: tuple = MESSAGES) -> None:
        self.rng = random.Random(seed)
        self.target_system = target_system
        self.messages = messages
        self._packers: dict[tuple[int, int, int], M.MAVLink] = {}
        self._kinds, self._weights = zip(*KINDS.items())
        self._bad_key = self.rng.randbytes(32)

    # ---------------------------------------------------------------- fields
    def _int(self, fmt: str, name: str) -> int:
        r = self.rng
        if name == "command":
            return r.choice(_COMMANDS) if r.random() < 0.9 else r.randrange(65536)
        if name == "target_system":
            x = r.random()
            return self.target_system if x < 0.7 else 0 if x < 0.85 else r.randrange(256)
        if name == "target_component":
            return r.choice((0, 1, 1, 1, r.randrange(256)))
        if name in ("seq", "count", "mission_type", "param_index", "frame") and r.random() < 0.6:
            return r.randrange(6)
        if r.random() < 0.5:
            return r.choice(_EDGES[fmt])
        bits = _BITS[fmt]
        return r.randrange(-(2 ** (bits - 1)), 2 ** (bits - 1)) if fmt.islower() else r.randrange(2**bits)

    def _float(self, fmt: str) -> float:
        r = self.rng
        v = r.choice(_FLOATS) if r.random() < 0.4 else r.gauss(0.0, 1e3)
        if fmt == "f" and math.isfinite(v):
            v = struct.unpack("<f", struct.pack("<f", max(-3.4e38, min(3.4e38, v))))[0]
        return v

    def _chars(self, n: int, name: str) -> bytes:
        r = self.rng
        if name == "param_id" and r.random() < 0.5:
            return r.choice(_NAMES)
        return r.randbytes(r.randrange(n + 1))

    def message(self, cls=None):
        """A message of ``cls`` (default: any of the dialect) with random field values."""
        cls = cls or self.rng.choice(self.messages)
        lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))
        args: list[object] = []
        for name, ftype in zip(cls.fieldnames, cls.fieldtypes):
            f = _FMT[ftype]
            n = lengths.get(name, 0)
            if f == "c":
                args.append(self._chars(max(n, 1), name))
            elif n:
                args.append([self._float(f) if f in "fd" else self._int(f, name) for _ in range(n)])
            else:
                args.append(self._float(f) if f in "fd" else self._int(f, name))
        return cls(*args)

    # ---------------------------------------------------------------- frames
    def _packer(self, signed_with: bytes | None = None) -> M.MAVLink:
        r = self.rng
        x = r.random()
        sysid = self.target_system if x < 0.01 else r.randrange(256)  # 1 %: our own id (an echo)
        compid = r.choice((190, 0, 1, r.randrange(256)))
        key = (sysid, compid, signed_with is not None)
        mav = self._packers.get(key)
        if mav is None:
            mav = self._packers[key] = M.MAVLink(None, srcSystem=sysid, srcComponent=compid)
            if signed_with is not None:
                mav.signing.secret_key = signed_with
                mav.signing.sign_outgoing = True
                mav.signing.link_id = r.randrange(256)
                mav.signing.timestamp = r.randrange(2**47)
        mav.seq = r.randrange(256)
        return mav

    def frame(self, *, signed_with: bytes | None = None, mavlink1: bool = False) -> bytes:
        """One frame with a valid CRC (a message whose values the wire cannot carry is redrawn)."""
        for _ in range(100):
            msg = self.message()
            if mavlink1 and msg.id > 255:
                continue
            try:
                return bytes(msg.pack(self._packer(signed_with), force_mavlink1=mavlink1))
            except (struct.error, OverflowError, ValueError, TypeError):
                continue
        return b""

    def datagram(self) -> tuple[str, bytes]:
        r = self.rng
        kind = r.choices(self._kinds, self._weights)[0]
        if kind == "valid":
            return kind, self.frame()
        if kind == "badsig":
            return kind, self.frame(signed_with=self._bad_key)
        if kind == "v1":
            return kind, self.frame(mavlink1=True)
        if kind == "multi":
            return kind, b"".join(self.frame() for _ in range(r.randrange(2, 4)))[:1024]
        if kind == "bitflip":
            flipped = bytearray(self.frame())
            if flipped:
                flipped[r.randrange(len(flipped))] ^= 1 << r.randrange(8)
            return kind, bytes(flipped)
        if kind == "truncated":
            f = self.frame()
            return kind, f[: r.randrange(max(len(f), 1))]
        if kind == "garbage":
            head = r.choice((b"", b"\xfd", b"\xfe"))
            return kind, head + r.randbytes(r.randrange(1, 300))
        if kind == "oversized":
            n = r.randrange(1025, 65000)
            return kind, (self.frame() * (n // 40 + 1))[:n] if r.random() < 0.5 else r.randbytes(n)
        return kind, b""
