"""The precompiled telemetry layouts (link/fastpack.py) against pymavlink's encoder, byte for byte."""

from __future__ import annotations

import math
import random
import struct

import pytest

from quadsitl.link.codec import Codec, M, new_parser
from quadsitl.link.fastpack import HOT_CLASSES, LAYOUTS, Packed, packed
from quadsitl.link.signing import Verifier

N_SAMPLES = 300  # seeded value sets per message type (half of them signed)

_INT_RANGES = {
    "uint8_t": (0, 2**8 - 1), "int8_t": (-(2**7), 2**7 - 1), "uint16_t": (0, 2**16 - 1),
    "int16_t": (-(2**15), 2**15 - 1), "uint32_t": (0, 2**32 - 1), "int32_t": (-(2**31), 2**31 - 1),
    "uint64_t": (0, 2**64 - 1), "int64_t": (-(2**63), 2**63 - 1),
}


def _scalar(rng: random.Random, ftype: str):
    if rng.random() < 0.3:
        return 0.0 if ftype in ("float", "double") else 0  # zero tails: the truncation's case
    if ftype in ("float", "double"):
        return rng.choice([rng.uniform(-1e4, 1e4), rng.gauss(0.0, 1.0), math.nan, math.inf, -0.0, 1e-40])
    lo, hi = _INT_RANGES[ftype]
    return rng.choice([lo, hi, rng.randint(lo, hi)])


def _values(rng: random.Random, cls) -> tuple:
    """Constructor-order values; sometimes without the trailing extension fields (defaults)."""
    out = []
    for name, ftype in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        n = cls.array_lengths[cls.ordered_fieldnames.index(name)]
        if ftype == "char":
            out.append(bytes(rng.randint(1, 126) for _ in range(rng.randint(0, n))))
        elif n:
            out.append([_scalar(rng, ftype) for _ in range(n)])
        else:
            out.append(_scalar(rng, ftype))
    if rng.random() < 0.2:
        out = out[: rng.randint(len(_required(cls)), len(out))]
    return tuple(out)


def _required(cls) -> list[str]:
    import inspect

    return [p.name for p in list(inspect.signature(cls.__init__).parameters.values())[1:]
            if p.default is inspect.Parameter.empty]


def _zeros(cls) -> tuple:
    """Every field zero (the payload truncated to its one kept byte)."""
    out = []
    for name, ftype in zip(cls.fieldnames, cls.fieldtypes, strict=True):
        n = cls.array_lengths[cls.ordered_fieldnames.index(name)]
        out.append(b"" if ftype == "char" else [0] * n if n else 0)
    return tuple(out)


def _reference(cls, values: tuple, seq: int, sysid: int, compid: int, signing) -> bytes:
    mav = M.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    mav.seq = seq
    if signing is not None:
        mav.signing.secret_key, mav.signing.link_id, mav.signing.timestamp = signing
        mav.signing.sign_outgoing = True
    return bytes(cls(*values).pack(mav))


@pytest.mark.parametrize("msg_id", sorted(HOT_CLASSES), ids=lambda i: HOT_CLASSES[i].msgname)
def test_layout_frames_equal_pymavlinks_over_seeded_values(msg_id):
    cls, layout = HOT_CLASSES[msg_id], LAYOUTS[msg_id]
    rng = random.Random(msg_id)
    lengths, signed = set(), 0
    for k in range(N_SAMPLES):
        values = _values(rng, cls) if k else _zeros(cls)
        seq, sysid, compid = rng.randrange(256), rng.randrange(256), rng.randrange(256)
        signing = None
        if k % 2:
            signing = (rng.randbytes(32), rng.randrange(256), rng.randrange(2**48))
            signed += 1
        try:
            want = _reference(cls, values, seq, sysid, compid, signing)
        except struct.error:  # a value the wire cannot carry: both encoders refuse it
            with pytest.raises(struct.error):
                layout.frame(values, seq, sysid, compid, signing)
            continue
        assert layout.frame(values, seq, sysid, compid, signing) == want, (cls.msgname, values)
        lengths.add(len(want))
    assert signed == N_SAMPLES // 2
    assert len(lengths) > 2  # truncation made frames of several lengths


def test_out_of_range_values_raise_as_pymavlink_does():
    layout = LAYOUTS[M.MAVLINK_MSG_ID_HEARTBEAT]
    with pytest.raises(struct.error):
        layout.frame((2, 12, 300, 0, 3, 3), 0, 1, 1)  # base_mode is a uint8
    with pytest.raises(struct.error):
        _reference(M.MAVLink_heartbeat_message, (2, 12, 300, 0, 3, 3), 0, 1, 1, None)


def _codec(key: bytes | None) -> Codec:
    verifier = Verifier(key, lambda: 1.7e9) if key else None
    return Codec(7, 1, verifier)


@pytest.mark.parametrize("key", [None, bytes(range(1, 33))], ids=["unsigned", "signed"])
def test_codec_encodes_packed_and_pymavlink_messages_alike_and_pymavlink_decodes_them(key):
    """Two codecs in the same state: one given Packed, one the pymavlink object of the same
    values; the frames (sequence numbers and signing timestamps included) are identical."""
    fast, ref = _codec(key), _codec(key)
    rng = random.Random(5)
    parser = new_parser(255, 190)
    for _ in range(200):
        msg_id = rng.choice(sorted(HOT_CLASSES))
        values = _values(rng, HOT_CLASSES[msg_id])
        p = packed(msg_id, values)
        try:
            want = ref.encode(p.message())
        except struct.error:
            continue
        got = fast.encode(p)
        assert got == want
        (msg,) = parser.parse_buffer(got)
        assert msg.get_type() == HOT_CLASSES[msg_id].msgname
        assert msg.get_seq() == (fast.tx.seq - 1) % 256
        assert bool(msg.get_header().incompat_flags & 1) == (key is not None)
    assert fast.stats.sent == ref.stats.sent > 150


def test_packed_names_its_message():
    p = packed(M.MAVLINK_MSG_ID_ATTITUDE, (1, 0.1, 0.2, 0.3, 0.0, 0.0, 0.0))
    assert isinstance(p, Packed)
    assert p.get_type() == "ATTITUDE"
    assert p.message().roll == pytest.approx(0.1)
