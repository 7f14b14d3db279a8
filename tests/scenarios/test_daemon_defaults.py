"""The daemon's default controllers (the paper's: QS_CTRL 3, never set here) on motion capture, in process and in lockstep (seeded,
no sockets): the vehicle `quadsitl up --position-source mocap` builds, flying missions with
no controller item. Errors are measured on the simulator's truth at each waypoint.

On GPS the same flights are tested through pymavlink in ``tests/peers/test_default_controllers.py``.
"""

from __future__ import annotations

import math
from pathlib import Path

from mission.formats import load_mission
from mission.mavlink_items import Cmd
from quadsitl.commander.state import ItemReached, MissionState
from quadsitl.guidance.mission import item_ned
from quadsitl.runtime.daemon import Daemon, DaemonConfig

EXAMPLES = Path(__file__).resolve().parents[2] / "mission" / "examples" / "missions"


def _fly(example: str, *, sim_s: float = 90.0) -> dict:
    d = Daemon(DaemonConfig(speed=None, instance=59, boot_targets=((), ()), position_source="mocap"))
    items = load_mission(EXAMPLES / example).items
    es, c = d.es, d.commander
    c.set_mission(items, 0)
    es.run_until(3_000_000)
    assert c.arm(es.t_us).ok and c.start_mission(es.t_us).ok
    run = {"items": items, "reached": {}, "track": [], "texts": [], "max_tilt_deg": 0.0}
    while es.t_us < sim_s * 1e6 and c.mission_state is not MissionState.COMPLETE:
        es.run_until(es.t_us + 20_000)
        tr = es.truth
        run["track"].append((tr.pos_ned_m, es.stack.active))
        for ev in c.drain_events():
            if isinstance(ev, ItemReached):
                run["reached"][ev.seq] = (tr.pos_ned_m, es.stack.active)
            elif hasattr(ev, "text"):
                run["texts"].append(ev.text)
    run["complete"] = c.mission_state is MissionState.COMPLETE
    return run


def _waypoints(run: dict, command: int):
    home = DaemonConfig().home
    return [(it.seq, item_ned(it, home, (0.0, 0.0, 0.0))) for it in run["items"] if it.command == command]


def test_a_waypoint_mission_on_mocap_is_flown_by_gpi_to_the_millimetre() -> None:
    run = _fly("square.yaml")  # at 3 m/s
    assert run["complete"] and not any("impact" in t for t in run["texts"]), run["texts"]
    errs = []
    for seq, wp in _waypoints(run, Cmd.NAV_WAYPOINT):
        truth, ctrl = run["reached"][seq]
        assert ctrl == "gpi"
        errs.append(math.dist(truth, wp))
    # measured: 2–8 mm at each waypoint when it is reported reached (print below)
    print("true error at each waypoint (m):", errs)
    assert max(errs) < 0.025, errs
    assert {c for _, c in run["track"] if c is not None} == {"gpi"}


def test_a_spline_mission_on_mocap_is_flown_by_tfl() -> None:
    run = _fly("splines.yaml")
    assert run["complete"] and not any("impact" in t for t in run["texts"]), run["texts"]
    on_path = [p for p, c in run["track"] if c == "tfl"]
    closest = [min(math.dist(p, wp) for p in on_path) for _, wp in _waypoints(run, Cmd.NAV_SPLINE_WAYPOINT)]
    # measured: 2–10 cm at the points along the path (the closest approach of the true track,
    # sampled at 50 Hz); 31 cm at its end, where TFL's point stabilisation stops short of the
    # end point (the mission waits at the path's end until the vehicle has passed its last knot)
    assert max(closest[:-1]) < 0.25 and closest[-1] < 0.9, closest
    assert [c for i, (_, c) in enumerate(run["track"]) if c and (i == 0 or run["track"][i - 1][1] != c)] == ["gpi", "tfl", "gpi"]


def test_a_waypoint_mission_on_mocap_at_the_default_cruise_speed_does_not_crash() -> None:
    run = _fly("waypoints.yaml")  # at MPC_XY_CRUISE (5 m/s)
    assert run["complete"], run["texts"]
    assert not any("impact" in t or "Tracking error" in t for t in run["texts"]), run["texts"]
    wps = _waypoints(run, Cmd.NAV_WAYPOINT)
    closest = [min(math.dist(p, wp) for p, _ in run["track"]) for _, wp in wps]
    # the true track's closest approach to each waypoint (sampled at 50 Hz, the vehicle holds
    # 2 s at each): measured 0.03-0.43 mm; GPI before the envelope work flew off here at 48° tilt
    assert len(closest) == 4 and max(closest) < 0.002, closest


def test_an_offboard_position_step_is_flown_by_gpi_on_gps() -> None:
    from quadsitl.commander.offboard import OffboardTarget
    from quadsitl.commander.state import Mode

    d = Daemon(DaemonConfig(speed=None, instance=59, boot_targets=((), ())))
    es, c = d.es, d.commander
    es.run_until(3_000_000)
    assert c.arm(es.t_us).ok and c.takeoff(es.t_us, 5.0).ok
    es.run_until(14_000_000)
    target = OffboardTarget(pos_ned_m=(4.0, -3.0, -5.0), yaw_rad=0.0)

    def stream(e) -> None:
        c.on_offboard_target(e.t_us, target)
        c.on_gcs_heartbeat(e.t_us)

    es.add_observer(20_000, stream)
    stream(es)
    assert c.set_mode(Mode.OFFBOARD, es.t_us).ok
    es.run_until(es.t_us + 10_000_000)
    # measured: 0.18 m from the target after 10 s on GPS fixes (GPI before the envelope
    # work hit the ground at 9 m/s here)
    assert es.stack.active == "gpi" and math.dist(es.truth.pos_ned_m, target.pos_ned_m) < 0.5
