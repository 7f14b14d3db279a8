"""Well-formed but hostile messages: random field values for every routed message type.

Nothing may raise out of the link core, the commander must stay consistent, and the link
must keep answering afterwards. Seeded, so a failure is reproducible.
"""

from __future__ import annotations

import math
import struct

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as M

from quadsitl.params import PARAMS

from .harness import Wire, of_type

ROUTED = ["COMMAND_LONG", "COMMAND_INT", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET",
          "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK", "MISSION_REQUEST_LIST",
          "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT",
          "HEARTBEAT", "SET_POSITION_TARGET_LOCAL_NED"]
_COMMANDS = [400, 176, 22, 21, 20, 300, 224, 192, 178, 193, 511, 510, 512, 520, 410, 31999]
_NAMES = [p.name for p in PARAMS]
_SPECIAL = [math.nan, math.inf, -math.inf, 0.0, -1.0, 1.0, 1e30, -1e30, 21196.0]


def _value(rng, fmt: str, name: str, length: int):
    if name == "param_id" and rng.random() < 0.6:
        return str(rng.choice(_NAMES)).encode()
    if fmt == "c" or name == "param_id":
        return bytes(rng.integers(32, 127, size=rng.integers(0, 17)).tolist())
    if fmt in "fd":
        v = float(rng.choice(_SPECIAL)) if rng.random() < 0.4 else float(rng.normal(0, 1e3))
        return struct.unpack("<f", struct.pack("<f", v))[0] if fmt == "f" and math.isfinite(v) and abs(v) < 3e38 else v
    bits = {"B": 8, "b": 8, "H": 16, "h": 16, "I": 32, "i": 32, "Q": 64, "q": 64}[fmt]
    signed = fmt.islower()
    if name == "command":
        return int(rng.choice(_COMMANDS))
    if name == "target_system":
        return 1
    if name == "target_component":
        return int(rng.choice([0, 1, 1, 1, 7]))
    if name == "mission_type" and rng.random() < 0.8:
        return 0
    if name == "frame" and rng.random() < 0.8:
        return int(rng.choice([0, 1, 2, 3, 5, 6]))
    if name in ("seq", "count") and rng.random() < 0.7:
        return int(rng.integers(0, 5))
    lo, hi = (-(2 ** (bits - 1)), 2 ** (bits - 1) - 1) if signed else (0, 2**bits - 1)
    return int(rng.integers(lo, hi, endpoint=True, dtype=np.int64)) if bits < 64 else int(rng.integers(0, 2**62))


_FMT = {"uint8_t": "B", "int8_t": "b", "uint16_t": "H", "int16_t": "h", "uint32_t": "I", "int32_t": "i",
        "uint64_t": "Q", "int64_t": "q", "float": "f", "double": "d", "char": "c"}


def _random_message(rng, kind: str):
    cls = getattr(M, f"MAVLink_{kind.lower()}_message")
    lengths = dict(zip(cls.ordered_fieldnames, cls.array_lengths))  # arrays, in wire order
    args = []
    for name, ftype in zip(cls.fieldnames, cls.fieldtypes):
        f = _FMT[ftype]
        n = lengths.get(name, 0)
        if n and f != "c":
            args.append([_value(rng, f, name, 0) for _ in range(n)])
        else:
            args.append(_value(rng, f, name, n))
    return cls(*args)


@pytest.mark.parametrize("seed", [1, 10, 11])  # 1 and 10 found real bugs once
def test_random_messages_never_escape_and_link_keeps_answering(seed):
    rng = np.random.default_rng(seed)
    w = Wire()
    sent = 0
    for i in range(3000):
        kind = ROUTED[int(rng.integers(len(ROUTED)))]
        try:
            msg = _random_message(rng, kind)
            data = msg.pack(w.client)
        except (struct.error, OverflowError, ValueError, TypeError):
            continue  # a value the wire format itself cannot carry
        w.send_raw(bytes(data))
        sent += 1
        if i % 50 == 0:
            w.advance(0.05)
    assert sent > 2000
    acks = w.link.commands.unsupported
    assert acks > 0  # the random commands did reach the command service
    assert w.link.unencodable == 0, getattr(w.link, "last_unencodable", "")  # every reply could be sent
    out = w.send(M.MAVLink_param_request_read_message(1, 1, b"QS_CTRL", -1))
    assert of_type(out, "PARAM_VALUE")
    assert of_type(w.advance(1.0), "HEARTBEAT")
    for name in w.params.to_mapping():
        assert math.isfinite(w.params.get(name))
