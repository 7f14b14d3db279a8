"""Mission protocol, vehicle side, in memory: upload, download, errors, loss, clear, current."""

from __future__ import annotations

import math

import numpy as np
from pymavlink.dialects.v20 import common as M

from .harness import HOME, Wire, of_type


def _wp(seq: int, dn_m: float, de_m: float, alt: float = 10.0, frame=M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command=M.MAV_CMD_NAV_WAYPOINT):
    lat = HOME.lat_deg + dn_m / 111_111.0
    lon = HOME.lon_deg + de_m / (111_111.0 * math.cos(math.radians(HOME.lat_deg)))
    return M.MAVLink_mission_item_int_message(
        1, 1, seq, frame, command, 1 if seq == 0 else 0, 1,
        0.0, 1.0, 0.0, math.nan, int(lat * 1e7), int(lon * 1e7), alt, 0,
    )


def upload(w: Wire, items, *, drop=None) -> list:
    """Run a client-side upload loop; ``drop(rng)`` decides per datagram if it is lost."""
    acks = []
    by_seq = {it.seq: it for it in items}
    queue = list(w.send(M.MAVLink_mission_count_message(1, 1, len(items), 0)))
    for _ in range(2000):
        while queue:
            m = queue.pop(0)
            if drop and drop():
                continue  # vehicle → client datagram lost
            if m.get_type() in ("MISSION_REQUEST_INT", "MISSION_REQUEST") and m.target_system == 255:
                if drop and drop():
                    continue  # client → vehicle datagram lost
                queue += w.send(by_seq[m.seq])
            elif m.get_type() == "MISSION_ACK" and m.target_system == 255:
                acks.append(m)
        if acks:
            return acks
        queue = w.advance(0.05)
    return acks


def download(w: Wire, *, pipelined: bool = False) -> list:
    out = w.send(M.MAVLink_mission_request_list_message(1, 1, 0))
    count = of_type(out, "MISSION_COUNT")[0].count
    seqs = list(range(count))
    if pipelined:
        seqs = seqs[::-1]
    got = {}
    for s in seqs:
        for m in of_type(w.send(M.MAVLink_mission_request_int_message(1, 1, s, 0)), "MISSION_ITEM_INT"):
            got[m.seq] = m
    return [got[i] for i in range(count)]


FIELDS = ("seq", "frame", "command", "current", "autocontinue", "param1", "param2", "param3", "x", "y", "z")


def _same(a, b) -> bool:
    return all(getattr(a, f) == getattr(b, f) or (isinstance(getattr(a, f), float) and math.isnan(getattr(a, f)) and math.isnan(getattr(b, f))) for f in FIELDS)


def test_upload_requests_are_targeted_and_round_trip_is_exact():
    w = Wire()
    items = [_wp(i, 10.0 * i, 5.0 * i) for i in range(4)]
    out = w.send(M.MAVLink_mission_count_message(1, 1, 4, 0))
    req = of_type(out, "MISSION_REQUEST_INT")[0]
    assert (req.target_system, req.target_component, req.seq) == (255, 190, 0)
    acks = upload(w, items)
    assert [a.type for a in acks] == [M.MAV_MISSION_ACCEPTED]
    assert len(w.stored) == 1 and len(w.commander.mission) == 4
    back = download(w)
    assert all(_same(a, b) for a, b in zip(items, back))
    back_rev = download(w, pipelined=True)
    assert all(_same(a, b) for a, b in zip(items, back_rev))


def test_invalid_item_precise_error_and_old_mission_kept():
    w = Wire()
    upload(w, [_wp(i, 10.0 * i, 0.0) for i in range(3)])
    before = w.commander.mission
    cases = [
        (_wp(1, 0, 0, command=31999), M.MAV_MISSION_UNSUPPORTED),
        (_wp(1, 0, 0, alt=math.nan), M.MAV_MISSION_INVALID_PARAM7),
        (M.MAVLink_mission_item_int_message(1, 1, 1, 6, 16, 0, 1, 0, 1, 0, math.nan, 950_000_000, 0, 10.0, 0), M.MAV_MISSION_INVALID_PARAM5_X),
    ]
    for bad, result in cases:
        items = [_wp(0, 1, 1), bad, _wp(2, 3, 3)]
        acks = upload(w, items)
        assert [a.type for a in acks] == [result]
        assert w.commander.mission == before
        assert len(download(w)) == 3
    out = w.send(M.MAVLink_mission_count_message(1, 1, 65_000, 0))
    assert of_type(out, "MISSION_ACK")[0].type == M.MAV_MISSION_NO_SPACE
    assert w.commander.mission == before


def test_legacy_mission_item_and_non_int_frame_accepted():
    w = Wire()
    lat, lon = HOME.lat_deg + 1e-4, HOME.lon_deg + 1e-4
    items = [M.MAVLink_mission_item_message(1, 1, 0, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, 16, 1, 1, 0, 1, 0, math.nan, lat, lon, 12.0, 0),
             M.MAVLink_mission_item_int_message(1, 1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT, 16, 0, 1, 0, 1, 0, math.nan, int(lat * 1e7), int(lon * 1e7), 15.0, 0)]
    acks = upload(w, items)
    assert [a.type for a in acks] == [M.MAV_MISSION_ACCEPTED]
    back = download(w)
    assert abs(back[0].x - round(lat * 1e7)) <= 40 and back[1].frame == M.MAV_FRAME_GLOBAL_RELATIVE_ALT


def test_upload_completes_with_20_percent_loss_both_ways():
    w = Wire()
    rng = np.random.default_rng(5)
    items = [_wp(i, 3.0 * i, 0.0) for i in range(30)]
    acks = upload(w, items, drop=lambda: rng.random() < 0.2)
    assert acks and acks[-1].type == M.MAV_MISSION_ACCEPTED
    assert all(_same(a, b) for a, b in zip(items, download(w)))


def test_rerequest_every_250ms_and_cancel_after_retries():
    w = Wire()
    w.send(M.MAVLink_mission_count_message(1, 1, 2, 0))
    reqs = of_type(w.advance(1.0), "MISSION_REQUEST_INT")
    assert 3 <= len(reqs) <= 5 and all(r.seq == 0 for r in reqs)
    out = w.advance(12.0)
    acks = of_type(out, "MISSION_ACK")
    assert acks and acks[-1].type == M.MAV_MISSION_OPERATION_CANCELLED
    assert w.commander.mission == ()


def test_count_zero_clear_and_set_current():
    w = Wire()
    upload(w, [_wp(i, 10.0 * i, 0.0) for i in range(3)])
    out = w.send(M.MAVLink_mission_set_current_message(1, 1, 2))
    cur = of_type(out + w.advance(0.5), "MISSION_CURRENT")[-1]
    assert cur.seq == 2 and cur.total == 3
    out = w.send(M.MAVLink_mission_clear_all_message(1, 1, 0))
    assert of_type(out, "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED
    assert w.commander.mission == ()
    upload(w, [_wp(0, 1.0, 0.0)])
    out = w.send(M.MAVLink_mission_count_message(1, 1, 0, 0))
    assert of_type(out, "MISSION_ACK")[0].type == M.MAV_MISSION_ACCEPTED
    assert w.commander.mission == ()
    cur = of_type(w.advance(0.6), "MISSION_CURRENT")[-1]
    assert cur.total == 0 and cur.mission_state == 1  # NO_MISSION


def test_last_item_again_repeats_a_lost_final_ack():
    w = Wire()
    items = [_wp(i, 3.0 * i, 0.0) for i in range(3)]
    assert [a.type for a in upload(w, items)] == [M.MAV_MISSION_ACCEPTED]
    again = of_type(w.send(items[-1]), "MISSION_ACK")
    assert [a.type for a in again] == [M.MAV_MISSION_ACCEPTED] and again[0].target_system == 255
    assert of_type(w.send(items[0]), "MISSION_ACK") == []  # not the last item: ignored
    assert len(w.stored) == 1  # and nothing was stored twice


# ------------------------------------------------------------------ checked before acknowledged
def test_a_checked_upload_is_acknowledged_with_its_verdict_and_a_refusal_keeps_the_old_mission():
    """With a ``check`` (the daemon plans in its worker), the final ACK waits for the verdict;
    the last item sent again meanwhile gets nothing (the ACK comes once, with the verdict);
    a refusal answers INVALID, says which item and why, and keeps the stored mission."""
    w = Wire()
    asked: list = []
    w.link.mission.check = lambda items, t_us: asked.append(items)
    good = [_wp(i, 3.0 * i, 0.0) for i in range(3)]
    assert upload(w, good) == []  # complete, but not acknowledged yet
    assert len(asked) == 1 and w.stored == []
    assert of_type(w.send(good[-1]), "MISSION_ACK") == []  # re-sent while checking: answered later
    acks = of_type(w._take(w.link.mission_checked(asked[0], None, w.t_us)), "MISSION_ACK")
    assert [a.type for a in acks] == [M.MAV_MISSION_ACCEPTED] and len(w.stored) == 1
    # an unflyable upload: refused with the planner's reason, the first mission kept
    bad = [_wp(i, 4.0 * i, 1.0) for i in range(4)]
    assert upload(w, bad) == []
    acks = of_type(w._take(w.link.mission_checked(asked[1], "item 2: follows a landing", w.t_us)), "MISSION_ACK")
    assert [a.type for a in acks] == [M.MAV_MISSION_INVALID]
    assert len(w.stored) == 1 and len(w.link.mission.items) == 3 and len(w.commander.mission) == 3
    texts = [m.text for m in w._take(w.link.tick(w.t_us)) if m.get_type() == "STATUSTEXT"]
    assert any("item 2: follows a landing" in t for t in texts), texts
    again = of_type(w.send(bad[-1]), "MISSION_ACK")  # its ACK lost: the same verdict again
    assert [a.type for a in again] == [M.MAV_MISSION_INVALID]
    assert len(download(w)) == 3


def test_a_verdict_on_a_superseded_upload_is_ignored():
    w = Wire()
    asked: list = []
    w.link.mission.check = lambda items, t_us: asked.append(items)
    first = [_wp(i, 3.0 * i, 0.0) for i in range(3)]
    second = [_wp(i, 2.0 * i, 2.0) for i in range(2)]
    assert upload(w, first) == [] and upload(w, second) == []  # the uploader started again
    assert w.link.mission_checked(asked[0], None, w.t_us) == []  # the first upload's verdict: void
    acks = of_type(w._take(w.link.mission_checked(asked[1], None, w.t_us)), "MISSION_ACK")
    assert [a.type for a in acks] == [M.MAV_MISSION_ACCEPTED] and len(w.link.mission.items) == 2
