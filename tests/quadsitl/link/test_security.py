"""The link's security, in memory: signing against real pymavlink signed frames, admission,
the controlling peer, the mission upload window, durable acknowledgements, sanitised text."""

from __future__ import annotations

import hashlib
import math

import pytest
from pymavlink.dialects.v20 import common as M

from quadsitl.link import signing
from quadsitl.link.core import Admission
from quadsitl.link.signing import Verifier

from .harness import Wire, of_type

KEY = bytes(range(1, 33))
NOW_UNIX_S = 1_800_000_000.0  # a fixed calendar time (2027): the tests never read the clock


class Clock:
    def __init__(self, t: float = NOW_UNIX_S) -> None:
        self.t = t

    def __call__(self) -> float:
        return self.t


def signed_client(key: bytes = KEY, sysid: int = 255, compid: int = 190, unix_s: float = NOW_UNIX_S + 0.01,
                  link_id: int = 1):
    """A pymavlink MAVLink object signing with ``key`` as ``setup_signing`` configures it (its
    clock starting just after the vehicle's boot)."""
    c = M.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    c.robust_parsing = True
    c.signing.secret_key = key
    c.signing.link_id = link_id
    c.signing.sign_outgoing = True
    c.signing.timestamp = signing.timestamp_from_unix(unix_s)
    return c


def plain_client(sysid: int = 255, compid: int = 190):
    c = M.MAVLink(None, srcSystem=sysid, srcComponent=compid)
    c.robust_parsing = True
    return c


def arm(p1: float = 1.0):
    return M.MAVLink_command_long_message(1, 1, M.MAV_CMD_COMPONENT_ARM_DISARM, 0, p1, *([math.nan] * 6))


def signed_wire(clock: Clock | None = None, **options) -> Wire:
    v = Verifier(KEY, clock or Clock())
    w = Wire(verifier=v, **options)
    w.client = signed_client()  # the Wire's own client signs; it also checks the vehicle's signatures
    return w


def acks(out):
    return [m.result for m in of_type(out, "COMMAND_ACK")]


# ------------------------------------------------------------------ the signature itself
def test_signature_is_sha256_of_key_and_frame_truncated_to_48_bits_like_pymavlink():
    c = signed_client(link_id=7)
    frame = bytes(arm().pack(c))
    assert frame[2] & signing.IFLAG_SIGNED and frame[-13] == 7
    ts = int.from_bytes(frame[-12:-6], "little")
    assert ts == signing.timestamp_from_unix(NOW_UNIX_S + 0.01)
    assert frame[-6:] == hashlib.sha256(KEY + frame[:-6]).digest()[:6] == signing.signature(KEY, frame[:-6])
    assert signing.timestamp_from_unix(signing.EPOCH_2015_UNIX_S + 1.0) == 100_000  # 10 µs units


def test_vehicle_signs_what_it_sends_and_pymavlink_verifies_it():
    w = signed_wire()
    out = w.advance(1.0)
    assert of_type(out, "HEARTBEAT")
    assert w.client.signing.goodsig_count >= len(out) > 0 and w.client.signing.badsig_count == 0
    other = signed_client(key=bytes(32 * [9]))  # a client with another key rejects them all
    raw = w.link.tick(w.t_us + 1_000_000)
    msgs = [m for d in raw for m in (other.parse_buffer(d) or [])]
    assert msgs and all(isinstance(m, M.MAVLink_bad_data) for m in msgs)


# ------------------------------------------------------------------ signed-only changes
def test_unsigned_arm_dropped_signed_arm_accepted_replay_refused():
    w = signed_wire()
    assert acks(w.send(arm(), client=plain_client())) == []  # dropped, no reply at all
    assert w.link.stats.unsigned_dropped == 1 and not w.commander.armed
    frame = bytes(arm().pack(w.client))
    assert acks(w.send_raw(frame)) == [M.MAV_RESULT_ACCEPTED] and w.commander.armed
    w.send(arm(0.0))  # disarm, signed
    assert not w.commander.armed
    assert acks(w.send_raw(frame)) == [] and not w.commander.armed  # the captured arm, replayed
    assert w.link.stats.replayed == 1


def test_wrong_key_and_zero_signature_dropped_and_a_forged_timestamp_moves_no_window():
    w = signed_wire()
    assert acks(w.send(arm(), client=signed_client(key=bytes(32 * [7])))) == []
    forged = bytearray(arm().pack(signed_client(unix_s=NOW_UNIX_S + 10**6)))
    forged[-6:] = bytes(6)  # signed flag, zero signature (what the issue found executed)
    assert acks(w.send_raw(bytes(forged))) == []
    assert w.link.stats.bad_signature == 2 and not w.commander.armed
    # the forged far-future timestamp was not believed: the real client's next frame passes
    assert acks(w.send(arm())) == [M.MAV_RESULT_ACCEPTED]


def test_stale_new_stream_refused_and_reads_stay_open_unless_all():
    w = signed_wire()
    old = signed_client(sysid=200, unix_s=NOW_UNIX_S - 120)  # two minutes behind our clock
    assert acks(w.send(arm(), client=old)) == [] and w.link.stats.replayed == 1
    read = M.MAVLink_param_request_read_message(1, 1, b"MPC_XY_CRUISE", -1)
    assert of_type(w.send(read, client=plain_client()), "PARAM_VALUE")  # reading needs no key
    ps = M.MAVLink_param_set_message(1, 1, b"MPC_XY_CRUISE", 7.0, M.MAV_PARAM_TYPE_REAL32)
    assert not of_type(w.send(ps, client=plain_client()), "PARAM_VALUE")
    assert w.params.get("MPC_XY_CRUISE") != 7.0
    strict = signed_wire(signing_required="all")
    assert not of_type(strict.send(read, client=plain_client()), "PARAM_VALUE")
    assert strict.link.last_admission is Admission.FRAME  # a valid frame, but nothing it may have
    assert of_type(strict.send(read), "PARAM_VALUE")


def test_restart_keeps_the_timestamp_window_closed():
    clock = Clock()
    w = signed_wire(clock)
    frame = bytes(arm().pack(w.client))
    assert acks(w.send_raw(frame)) == [M.MAV_RESULT_ACCEPTED]
    saved = w.link.verifier.to_mapping()
    # the daemon restarts: the saved window and a boot floor at the wall clock
    streams, floor = Verifier.from_mapping(saved)
    clock.t += 5.0
    w2 = Wire(verifier=Verifier(KEY, clock, streams=streams, floor=floor))
    assert acks(w2.send_raw(frame)) == [] and w2.link.stats.replayed == 1
    # a frame signed before the restart on a stream the last save did not see is refused too
    late = bytes(arm().pack(signed_client(sysid=201, unix_s=NOW_UNIX_S + 1.0)))
    assert acks(w2.send_raw(late)) == []
    # and a client signing from now on is accepted
    assert acks(w2.send(arm(), client=signed_client(unix_s=clock.t + 0.1))) == [M.MAV_RESULT_ACCEPTED]


def test_setup_signing_only_on_a_signed_link():
    new_key = bytes(range(100, 132))
    setup = M.MAVLink_setup_signing_message(1, 1, list(new_key), signing.timestamp_from_unix(NOW_UNIX_S))
    plain = Wire()
    plain.send(setup)  # without a key: nobody may switch signing on (and lock the owner out)
    assert plain.link.verifier is None and plain.link.codec.tx.signing.secret_key is None
    got = []
    w = signed_wire(on_signing_key=got.append)
    w.send(setup, client=plain_client())
    assert w.link.verifier.key == KEY and not got
    w.send(setup)
    assert w.link.verifier.key == new_key and got == [new_key]
    old = w.client
    w.client = signed_client(key=new_key, unix_s=NOW_UNIX_S + 1)  # reads (and checks) with the new key
    w.send(arm(), client=old)  # the old key no longer works
    assert not w.commander.armed and w.link.stats.bad_signature == 1
    assert acks(w.send(arm())) == [M.MAV_RESULT_ACCEPTED] and w.commander.armed


# ------------------------------------------------------------------ admission, amplification
def test_admission_levels():
    w = Wire()
    w.send_raw(b"\x00")
    assert w.link.last_admission is Admission.NONE
    bad = bytearray(M.MAVLink_param_request_list_message(1, 1).pack(plain_client()))
    bad[-1] ^= 0xFF
    w.send_raw(bytes(bad))
    assert w.link.last_admission is Admission.NONE  # a bad CRC admits nothing
    w.send(M.MAVLink_param_request_list_message(1, 1))
    assert w.link.last_admission is Admission.FRAME
    w.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, 8, 0, 0, 4, 3))
    assert w.link.last_admission is Admission.ADMIT
    s = signed_wire()
    s.send(M.MAVLink_param_request_list_message(1, 1))
    assert s.link.last_admission is Admission.SIGNED  # signed with our key


# ------------------------------------------------------------------ the controlling peer
def _fly(w: Wire, client, source) -> None:
    hb = M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE, 3)
    w.send(hb, client=client, source=source)  # the ground station is heard, then arms and takes off
    assert acks(w.send(arm(), client=client, source=source)) == [M.MAV_RESULT_ACCEPTED]
    to = M.MAVLink_command_long_message(1, 1, M.MAV_CMD_NAV_TAKEOFF, 0, *([math.nan] * 7))
    assert acks(w.send(to, client=client, source=source)) == [M.MAV_RESULT_ACCEPTED]
    w.vehicle.on_ground = False


def test_link_loss_fires_when_the_controlling_gcs_goes_silent_despite_a_third_peer():
    w = Wire()
    gcs, third = plain_client(255, 190), plain_client(250, 190)
    hb = M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE, 3)
    _fly(w, gcs, ("gcs", ("127.0.0.1", 5000)))
    assert w.link.controller == (("gcs", ("127.0.0.1", 5000)), 255, 190)
    texts = []
    for _ in range(15):  # 15 s: the controlling GCS is silent, a third peer heartbeats at 1 Hz
        w.send(hb, client=third, source=("api", ("127.0.0.1", 6000)))
        # the same ids from another address are another peer too
        w.send(hb, client=plain_client(255, 190), source=("api", ("127.0.0.1", 6001)))
        texts += [m.text for m in of_type(w.advance(1.0), "STATUSTEXT")]
    assert any("Data link lost" in t for t in texts), texts


def test_heartbeats_of_the_controlling_gcs_keep_the_link():
    w = Wire()
    gcs = plain_client(255, 190)
    hb = M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE, 3)
    _fly(w, gcs, "a")
    texts = []
    for _ in range(15):
        w.send(hb, client=gcs, source="a")
        texts += [m.text for m in of_type(w.advance(1.0), "STATUSTEXT")]
    assert not any("Data link lost" in t for t in texts), texts


def test_with_a_key_any_signed_gcs_feeds_the_link_and_unsigned_ones_do_not():
    w = signed_wire()
    hb = M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, M.MAV_STATE_ACTIVE, 3)
    _fly(w, w.client, "a")
    second = signed_client(sysid=250, unix_s=NOW_UNIX_S)
    texts = []
    for _ in range(15):
        w.send(hb, client=second, source="b")  # another holder of the key
        texts += [m.text for m in of_type(w.advance(1.0), "STATUSTEXT")]
    assert not any("Data link lost" in t for t in texts), texts
    w2 = signed_wire()
    _fly(w2, w2.client, "a")
    texts = []
    for _ in range(15):
        w2.send(hb, client=plain_client(255, 190), source="a")  # unsigned, even with the same ids
        texts += [m.text for m in of_type(w2.advance(1.0), "STATUSTEXT")]
    assert any("Data link lost" in t for t in texts), texts


# ------------------------------------------------------------------ no lockouts
def _item(seq: int):
    return M.MAVLink_mission_item_int_message(1, 1, seq, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_NAV_WAYPOINT,
                                              0, 1, 0, 0, 0, math.nan, 473977420 + seq * 1000, 85455940, 20.0, 0)


def test_another_peers_count_is_denied_with_a_reason_only_while_the_upload_lives():
    w = Wire()
    other = plain_client(250, 190)
    reqs = of_type(w.send(M.MAVLink_mission_count_message(1, 1, 3, 0)), "MISSION_REQUEST_INT")
    assert reqs and reqs[0].target_system == 255
    out = w.send(M.MAVLink_mission_count_message(1, 1, 2, 0), client=other)
    denied = of_type(out, "MISSION_ACK")
    assert denied[0].type == M.MAV_MISSION_DENIED and denied[0].target_system == 250
    assert "upload from 255/190 in progress" in "".join(t.text for t in of_type(out, "STATUSTEXT"))
    # the owner abandons it: after the protocol's timeout (5 s of its time) the window is gone
    w.advance(4.5)
    assert of_type(w.send(M.MAVLink_mission_count_message(1, 1, 2, 0), client=other), "MISSION_ACK")
    ended = of_type(w.advance(1.0), "MISSION_ACK")
    assert ended and ended[0].type == M.MAV_MISSION_OPERATION_CANCELLED and ended[0].target_system == 255
    reqs = of_type(w.send(M.MAVLink_mission_count_message(1, 1, 2, 0), client=other), "MISSION_REQUEST_INT")
    assert reqs and reqs[0].target_system == 250
    # progress keeps the window; repeated COUNTs of the owner do not
    for seq in range(2):
        w.advance(3.0)
        out = w.send(_item(seq), client=other)
    assert of_type(out, "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED


# ------------------------------------------------------------------ durable acknowledgements
def test_acknowledgements_wait_for_the_durable_write():
    submitted = []
    w = Wire(persist=lambda kind, version: submitted.append((kind, version)))
    ps = M.MAVLink_param_set_message(1, 1, b"MPC_XY_CRUISE", 7.0, M.MAV_PARAM_TYPE_REAL32)
    assert not of_type(w.send(ps), "PARAM_VALUE") and submitted == [("params", 1)]
    assert not of_type(w.send(ps), "PARAM_VALUE")  # the same value again: still not on disk
    assert not w.link.durable("params", 1, False, w.t_us)  # the write failed: no echo
    w.send(M.MAVLink_param_set_message(1, 1, b"MPC_XY_CRUISE", 8.0, M.MAV_PARAM_TYPE_REAL32))
    out = w._take(w.link.durable("params", 2, True, w.t_us))
    assert [round(m.param_value, 3) for m in of_type(out, "PARAM_VALUE")] == [8.0]
    assert of_type(w.send(ps), "PARAM_VALUE") == [] and submitted[-1] == ("params", 3)
    clear = M.MAVLink_mission_clear_all_message(1, 1, 0)
    merged = w.link.held_merged
    for _ in range(3):  # a flood of one request: one answer, once the first change is on disk
        assert not of_type(w.send(clear), "MISSION_ACK")
    out = w._take(w.link.durable("mission", 1, True, w.t_us))
    assert [m.type for m in of_type(out, "MISSION_ACK")] == [M.MAV_MISSION_ACCEPTED]
    assert w.link.held_merged == merged + 2 and not w._take(w.link.durable("mission", 3, True, w.t_us))
    assert not of_type(w.send(clear), "MISSION_ACK")
    out = w._take(w.link.durable("mission", 4, False, w.t_us))
    assert [m.type for m in of_type(out, "MISSION_ACK")] == [M.MAV_MISSION_ERROR]


# ------------------------------------------------------------------ untrusted text
def test_param_id_bytes_are_sanitised_before_any_text():
    w = Wire()
    evil = b"\x1b[2J\x07X\xff"
    out = w.send(M.MAVLink_param_set_message(1, 1, evil, 1.0, M.MAV_PARAM_TYPE_REAL32))
    texts = [t.text for t in of_type(out, "STATUSTEXT")]
    assert texts[0].startswith("PARAM_SET: unknown parameter \\x1b[2J\\x07X")
    assert all(32 <= ord(ch) < 127 for t in texts for ch in t)


def test_the_vehicles_own_symbols_are_spelled_out():
    from quadsitl.link.convert import printable

    assert printable("roll rate 390°/s, v²κ ≤ 2", 80) == "roll rate 390 deg/s, v^2k <= 2"


@pytest.mark.parametrize("raw", ["caf\u00e9 \u2192", "\x00\x1b" * 300])
def test_printable_bounds_and_escapes(raw):
    from quadsitl.link.convert import STATUSTEXT_MAX, printable

    out = printable(raw, STATUSTEXT_MAX)
    assert len(out) <= STATUSTEXT_MAX and all(32 <= ord(ch) < 127 for ch in out)
