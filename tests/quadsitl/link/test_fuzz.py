"""Well-formed but hostile messages (``quadsitl.link.fuzz``): random field values for every
routed message type, then 10⁴ datagrams over the whole dialect, malformed ones included.

Nothing may raise out of the link core, the commander must stay consistent, and the link
must keep answering afterwards; with a signing key, nothing of it changes the vehicle.
Seeded, so a failure is reproducible.
"""

from __future__ import annotations

import math
import struct

import pytest
from pymavlink.dialects.v20 import common as M

from quadsitl.link.fuzz import MESSAGES, FrameFuzzer
from quadsitl.link.signing import Verifier

from .harness import Wire, of_type

ROUTED = ["COMMAND_LONG", "COMMAND_INT", "PARAM_REQUEST_LIST", "PARAM_REQUEST_READ", "PARAM_SET",
          "MISSION_COUNT", "MISSION_ITEM_INT", "MISSION_ITEM", "MISSION_ACK", "MISSION_REQUEST_LIST",
          "MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_CLEAR_ALL", "MISSION_SET_CURRENT",
          "HEARTBEAT", "SET_POSITION_TARGET_LOCAL_NED"]
@pytest.mark.parametrize("seed", [1, 10, 11])  # 1 and 10 found real bugs once
def test_random_messages_never_escape_and_link_keeps_answering(seed):
    fuzz = FrameFuzzer(seed, target_system=1)
    rng = fuzz.rng
    w = Wire()
    sent = 0
    for i in range(3000):
        kind = ROUTED[rng.randrange(len(ROUTED))]
        try:
            msg = fuzz.message(getattr(M, f"MAVLink_{kind.lower()}_message"))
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


def _state(w: Wire):
    c = w.commander
    return (w.params.to_mapping(), c.mission, c.armed, c.mode, w.link.streams.interval_us)


@pytest.mark.parametrize("signed", [False, True])
def test_ten_thousand_datagrams_over_the_whole_dialect(signed):
    assert len(MESSAGES) > 200
    w = Wire(verifier=Verifier(bytes(range(1, 33)), lambda: 1.8e9)) if signed else Wire()
    before = _state(w)
    fuzz = FrameFuzzer(7, target_system=1)
    kinds = set()
    for i in range(10_000):
        kind, data = fuzz.datagram()
        kinds.add(kind)
        w.link.receive(data, w.t_us, ("gcs", ("127.0.0.1", 40000 + i % 50)))
        if i % 100 == 0:
            w.advance(0.02)
    assert kinds == {"valid", "badsig", "v1", "multi", "bitflip", "truncated", "garbage", "oversized", "empty"}
    s = w.link.stats
    assert s.messages > 3000 and s.bad_crc > 0 and s.garbage + s.truncated > 0
    assert w.link.unencodable == 0, getattr(w.link, "last_unencodable", "")
    if signed:  # nothing unsigned may change the vehicle
        assert _state(w) == before and s.unsigned_dropped > 100 and s.bad_signature > 0
    out = w.send(M.MAVLink_param_request_read_message(1, 1, b"QS_CTRL", -1))
    assert of_type(out, "PARAM_VALUE")
    assert of_type(w.advance(1.0), "HEARTBEAT")  # its rate cannot be changed by a peer
    for name in w.params.to_mapping():
        assert math.isfinite(w.params.get(name))
