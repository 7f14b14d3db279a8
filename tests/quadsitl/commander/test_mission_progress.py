"""Mission progress from the vehicle's state, on the real simulator (in process, lockstep, motion
capture, seeded): the daemon's own vehicle flies the mission; the test reads the simulator's
truth at every MISSION_ITEM_REACHED the commander emits.

- A 40 m square at 10 m/s flown by the PID baseline, which cannot keep that speed (it lags by
  35 m without the governor): every item is reached in order with the *true* position within
  the item's acceptance radius (2 m, vertical NAV_MC_ALT_RAD 0.8 m), because the governor slows
  the mission's time (rate down to about 0.4) so the reference waits for the vehicle.
- The same flight without the governor: the reference runs away, the vehicle cuts the last
  corner, and that item is given up (a WARNING), never reported reached — the clock alone
  reaches nothing.
- A hold starts on arrival: the vehicle is inside the radius for the whole hold after the item
  is reported.
- A spline run flown by TFL: each knot is reported when the along-path position has passed it,
  with the true position within NAV_ACC_RAD (set to 1 m here).
"""

from __future__ import annotations

import math

from mission.geo import geodetic_from_ned
from mission.mavlink_items import Cmd, Frame, MissionItem
from quadsitl.commander import mission_runner
from quadsitl.commander.state import ItemReached, MissionState
from quadsitl.runtime.daemon import Daemon, DaemonConfig

SQUARE = [(40.0, 0.0), (40.0, 40.0), (0.0, 40.0), (0.0, 0.0)]
ALT_M = 5.0


def _daemon(ctrl: int) -> Daemon:
    d = Daemon(DaemonConfig(speed=None, instance=58, boot_targets=((), ()), position_source="mocap"))
    d.params.set("QS_CTRL", ctrl)
    d.params.set("QS_CTRL_GND", ctrl)
    return d


def _wp(d: Daemon, seq: int, cmd: int, n: float, e: float, **kw) -> MissionItem:
    lat, lon, _ = geodetic_from_ned((n, e, 0.0), d.cfg.home)
    return MissionItem(seq=seq, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=cmd, x=round(lat * 1e7),
                       y=round(lon * 1e7), z=ALT_M, **kw)


def _square(d: Daemon, speed_m_s: float, *, hold_s: float = 0.0) -> list[MissionItem]:
    items = [MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_TAKEOFF, z=ALT_M),
             MissionItem(seq=1, frame=Frame.MISSION, command=Cmd.DO_CHANGE_SPEED, param1=1.0, param2=speed_m_s,
                         param3=-1.0)]
    items += [_wp(d, 2 + k, Cmd.NAV_WAYPOINT, n, e, param1=hold_s if k == 1 else 0.0, param2=2.0)
              for k, (n, e) in enumerate(SQUARE)]
    return items


def _fly(d: Daemon, items: list[MissionItem], sim_s: float = 100.0) -> dict:
    es, c = d.es, d.commander
    c.set_mission(items, 0)
    es.run_until(3_000_000)
    assert c.arm(es.t_us).ok and c.start_mission(es.t_us).ok
    run = {"reached": [], "track": [], "texts": [], "max_err_m": 0.0, "min_rate": 1.0}
    while es.t_us < sim_s * 1e6 and c.mission_state is not MissionState.COMPLETE:
        es.run_until(es.t_us + 20_000)
        truth = es.truth.pos_ned_m
        run["track"].append((es.t_us, truth))
        if c.runner.flying:
            run["min_rate"] = min(run["min_rate"], c.runner.rate)
            run["max_err_m"] = max(run["max_err_m"], math.dist(c.reference(es.t_us).pos_ned_m, truth))
        for ev in c.drain_events():
            if isinstance(ev, ItemReached):
                run["reached"].append((ev.seq, truth, es.t_us))
            else:
                run["texts"].append(ev.text)
    run["complete"] = c.mission_state is MissionState.COMPLETE
    return run


def _errors(run: dict, targets: dict[int, tuple[float, float, float]]) -> dict[int, tuple[float, float]]:
    """(horizontal, vertical) true error at each reported waypoint."""
    out = {}
    for seq, p, _ in run["reached"]:
        if seq in targets:
            q = targets[seq]
            out[seq] = (math.hypot(p[0] - q[0], p[1] - q[1]), abs(p[2] - q[2]))
    return out


def _corners() -> dict[int, tuple[float, float, float]]:
    return {2 + k: (n, e, -ALT_M) for k, (n, e) in enumerate(SQUARE)}


def test_a_square_too_fast_for_the_vehicle_is_reported_where_the_vehicle_really_is():
    d = _daemon(0)
    run = _fly(d, _square(d, 10.0))
    assert run["complete"], run["texts"]
    assert [s for s, _, _ in run["reached"]] == list(range(6)), run["texts"]
    errs = _errors(run, _corners())
    print("true error (horizontal, vertical) at each corner when reported:", errs,
          "max reference-truth", run["max_err_m"], "min rate", run["min_rate"])
    # measured: 1.24-1.37 m horizontally, 0.00 m vertically; the radius is 2 m and 0.8 m
    assert all(h <= 2.0 and v <= 0.8 for h, v in errs.values()), errs
    # the governor held the reference within 1.61 m of the vehicle, slowing time to 0.42
    assert run["min_rate"] < 0.6 and run["max_err_m"] < 2.5, (run["min_rate"], run["max_err_m"])
    assert not any("not reached" in t or "Tracking error" in t for t in run["texts"]), run["texts"]


def test_without_the_governor_the_reference_runs_away_and_the_cut_corner_is_not_reported(monkeypatch):
    monkeypatch.setattr(mission_runner, "GOVERNOR_ERR_M", math.inf)
    d = _daemon(0)
    run = _fly(d, _square(d, 10.0))
    seqs = [s for s, _, _ in run["reached"]]
    # measured: the reference 35 m ahead; the vehicle cut the corner of item 4 by 40 m
    assert run["max_err_m"] > 10.0 and run["min_rate"] == 1.0
    assert 4 not in seqs and seqs == sorted(seqs), (seqs, run["texts"])
    assert any(t.startswith("Mission item 4 not reached") for t in run["texts"]), run["texts"]
    errs = _errors(run, _corners())
    assert all(h <= 2.0 and v <= 0.8 for h, v in errs.values()), errs  # what is reported is true


def test_a_hold_starts_when_the_vehicle_arrives():
    d = _daemon(0)
    run = _fly(d, _square(d, 10.0, hold_s=3.0))
    assert run["complete"], run["texts"]
    _, _, t_us = next(r for r in run["reached"] if r[0] == 3)
    q = _corners()[3]
    during = [p for t, p in run["track"] if t_us <= t <= t_us + 3_000_000]
    far = max(math.hypot(p[0] - q[0], p[1] - q[1]) for p in during)
    left_s = next(t - t_us for t, p in run["track"] if t > t_us and math.hypot(p[0] - q[0], p[1] - q[1]) > 0.5) * 1e-6
    print("farthest from the corner during its hold:", far, "m; 0.5 m away", left_s, "s after it was reported")
    # measured: 0.015 m for the 3 s after the report; 0.5 m away 10.5 s after it (the 3 s hold,
    # the turn in place to face the next leg, the start of the leg)
    assert len(during) >= 140 and far <= 0.05, far
    assert 3.0 <= left_s <= 12.0, left_s


def test_a_spline_run_is_reported_knot_by_knot_as_tfl_passes_each():
    d = _daemon(2)  # tfl: the spline run is a path flown by TFL
    d.params.set("QS_CTRL_GND", 0)
    d.params.set("NAV_ACC_RAD", 1.0)
    pts = [(0.0, 0.0), (6.0, 2.0), (12.0, 0.0), (18.0, -2.0), (24.0, 0.0)]
    items = [MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_TAKEOFF, z=ALT_M)]
    items += [_wp(d, 1 + k, Cmd.NAV_SPLINE_WAYPOINT, n, e) for k, (n, e) in enumerate(pts)]
    run = _fly(d, items, sim_s=80.0)
    assert run["complete"], run["texts"]
    assert [s for s, _, _ in run["reached"]] == list(range(len(items))), run["texts"]
    errs = _errors(run, {1 + k: (n, e, -ALT_M) for k, (n, e) in enumerate(pts)})
    print("true error (horizontal, vertical) at each knot when reported:", errs)
    assert all(h <= 1.0 and v <= 0.8 for h, v in errs.values()), errs
    # measured: 0.6-9.6 cm horizontally, 0.4 mm vertically (motion capture)
    assert max(h for h, _ in errs.values()) < 0.3, errs
    # reported in the order the vehicle passed them along the path (north increasing)
    norths = [p[0] for s, p, _ in run["reached"] if s >= 1]
    assert norths == sorted(norths), norths
