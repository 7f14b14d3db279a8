"""The daemon's controllers: all built, flown as QS_CTRL says, reported on the wire, and gains
that do not build refused where they are set (in process, lockstep, no sockets)."""

from __future__ import annotations

import dataclasses
import json
import math

import pytest

from quadsitl.link.codec import M
from quadsitl.params import PARAMS, ParamTable
from quadsitl.runtime.daemon import Daemon, DaemonConfig

CFG = DaemonConfig(speed=None, instance=58, boot_targets=((), ()))


def _wide_table() -> ParamTable:
    """The parameter table with QS_GPI_W_XY's range opened below 0: a value GPI refuses
    (no shipped range lets one through, which is the point of the ranges)."""
    specs = tuple(dataclasses.replace(s, min=-10.0) if s.name == "QS_GPI_W_XY" else s for s in PARAMS)
    return ParamTable(specs)


def _texts(d: Daemon) -> list[str]:
    return [e.text for e in d.commander.drain_events() if hasattr(e, "text")]


def _ctrl_values(msgs) -> list[int]:
    return [m.value for m in msgs if m.get_type() == "NAMED_VALUE_INT" and m.name.rstrip("\x00") == "CTRL"]


def _decode(d: Daemon, datagrams: list[bytes]) -> list:
    parser = M.MAVLink(None, srcSystem=255, srcComponent=190)
    parser.robust_parsing = True
    out = []
    for data in datagrams:
        out += [m for m in (parser.parse_buffer(data) or []) if not isinstance(m, M.MAVLink_bad_data)]
    return out


def test_every_controller_is_built_and_the_paper_controllers_are_the_default() -> None:
    d = Daemon(CFG)
    assert set(d.es.stack.controllers) == {"pid", "gpi", "tfl"}
    assert d.params.controller_choice() == "paper" and d.params.controller_choice("QS_CTRL_GND") == "paper"


def test_take_off_is_flown_and_reported_by_gpi_then_pid_when_qs_ctrl_says_so() -> None:
    d = Daemon(CFG)  # the defaults: GPI takes off
    es, c = d.es, d.commander
    es.run_until(3_000_000)  # estimator settled
    assert _ctrl_values(_decode(d, d.link.tick(es.t_us))) in ([], [-1])  # idle
    assert c.arm(es.t_us).ok and c.takeoff(es.t_us, 3.0).ok
    es.run_until(es.t_us + 6_000_000)
    assert es.stack.active == "gpi" and d.view.controller == "gpi"
    assert "Controller gpi: GPI trajectory tracking" in _texts(d)
    out = _decode(d, d.link.tick(es.t_us))
    assert set(_ctrl_values(out)) == {1}  # as QS_CTRL numbers it (at the change and at 1 Hz)
    # QS_CTRL = 0 in the air: the commander's hold is flown by the PID, and the vehicle says so
    d.link.params.on_message(M.MAVLink_param_set_message(1, 1, b"QS_CTRL", 0.0, M.MAV_PARAM_TYPE_REAL32), es.t_us)
    assert d.params.controller_choice() == "pid"
    es.run_until(es.t_us + 1_000_000)
    assert es.stack.active == "pid" and d.view.controller == "pid"
    assert "Controller pid: cascaded PID baseline" in _texts(d)
    assert set(_ctrl_values(_decode(d, d.link.tick(es.t_us)))) == {0}
    truth = es.truth.pos_ned_m
    assert truth[2] == pytest.approx(-3.0, abs=0.3)  # it flew the climb, and holds


def test_a_gain_that_does_not_build_is_refused_when_set_with_the_reason() -> None:
    d = Daemon(CFG, params=_wide_table())
    gpi_before = d.es.stack.controllers["gpi"]
    reply = d.link.params.on_message(
        M.MAVLink_param_set_message(1, 1, b"QS_GPI_W_XY", -1.0, M.MAV_PARAM_TYPE_REAL32), 0)
    assert [m.param_value for m in reply] == [6.0]  # the kept value is echoed
    assert d.params.get("QS_GPI_W_XY") == 6.0
    assert d.es.stack.controllers["gpi"] is gpi_before
    texts = _texts(d)
    assert any(t.startswith("Param refused: QS_GPI_W_XY: gpi refuses the gains: controller_profile.x: omega_rad_s")
               for t in texts), texts
    # armed: checked now, applied after disarming
    d.es.run_until(3_000_000)
    assert d.commander.arm(d.es.t_us).ok
    d.link.params.on_message(M.MAVLink_param_set_message(1, 1, b"QS_GPI_W_XY", -2.0, M.MAV_PARAM_TYPE_REAL32), d.es.t_us)
    assert d.params.get("QS_GPI_W_XY") == 6.0
    d.link.params.on_message(M.MAVLink_param_set_message(1, 1, b"QS_GPI_W_XY", 4.0, M.MAV_PARAM_TYPE_REAL32), d.es.t_us)
    assert d.params.get("QS_GPI_W_XY") == 4.0 and d.es.stack.controllers["gpi"] is gpi_before
    assert d.commander.disarm(d.es.t_us).ok
    d.es.run_until(d.es.t_us + 100_000)
    assert d.es.stack.controllers["gpi"] is not gpi_before


def test_stored_gains_that_do_not_build_are_reset_at_boot_with_a_warning(tmp_path) -> None:
    (tmp_path / "params.json").write_text(json.dumps({"format": 1, "params": {"QS_GPI_W_XY": -1.0, "MPC_XY_CRUISE": 4.0}}))
    d = Daemon(dataclasses.replace(CFG, state_dir=tmp_path), params=_wide_table())
    assert d.params.get("QS_GPI_W_XY") == 6.0 and d.params.get("MPC_XY_CRUISE") == 4.0
    assert set(d.es.stack.controllers) == {"pid", "gpi", "tfl"}
    assert any("QS_GPI_W_XY" in t and "reset to default" in t for t in _texts(d))


def test_sim_state_carries_the_truth_only_when_a_peer_asks_for_it() -> None:
    from mission.geo import ned_from_geodetic

    d = Daemon(CFG)
    es = d.es
    es.run_until(1_000_000)
    assert not [m for m in _decode(d, d.link.tick(es.t_us)) if m.get_type() == "SIM_STATE"]
    assert d.link.streams.set_interval(M.MAVLINK_MSG_ID_SIM_STATE, 100_000, es.t_us).name == "ACCEPTED"
    sims = [m for m in _decode(d, d.link.tick(es.t_us)) if m.get_type() == "SIM_STATE"]
    assert len(sims) == 1
    s = sims[0]
    ned = ned_from_geodetic(s.lat_int * 1e-7, s.lon_int * 1e-7, s.alt, CFG.home)
    assert ned == pytest.approx(es.truth.pos_ned_m, abs=0.015)  # 1e-7° is 1.1 cm
    assert (s.q1, s.q2, s.q3, s.q4) == pytest.approx(es.truth.q_ned_frd, abs=1e-6)


# --------------------------------------------------------------------------- every kind of flight
class _Flight:
    """The daemon at its defaults (no parameter set), flown in lockstep; the controller it
    reports (NAMED_VALUE_INT CTRL, STATUSTEXT) read from its link output, per phase."""

    def __init__(self, position_source: str) -> None:
        self.d = d = Daemon(dataclasses.replace(CFG, position_source=position_source))
        assert d.params.controller_choice() == "paper" and d.params.controller_choice("QS_CTRL_GND") == "paper"
        self.es, self.c = d.es, d.commander
        self.parser = M.MAVLink(None, srcSystem=255, srcComponent=190)
        self.parser.robust_parsing = True
        self.ctrl: dict[object, set[int]] = {}  # phase -> CTRL values reported in it
        self.flown: dict[object, set[str | None]] = {}  # phase -> stack.active seen in it
        self.engaged: list[str] = []  # "Controller ..." STATUSTEXTs, in order
        self.warnings: list[str] = []
        self.seq = 0  # MISSION_CURRENT

    def run(self, seconds: float, phase: object = None, until=None, *, gcs: bool = True) -> None:
        """``gcs``: a ground station's heartbeats reach the vehicle (False: the link is lost)."""
        es, end = self.es, self.es.t_us + round(seconds * 1e6)
        while es.t_us < end and not (until and until()):
            es.run_until(es.t_us + 20_000)
            if gcs:
                self.c.on_gcs_heartbeat(es.t_us)
            key = self.seq if phase is None else phase
            self.flown.setdefault(key, set()).add(es.stack.active)
            for data in self.d.link.tick(es.t_us):
                for m in self.parser.parse_buffer(data) or []:
                    kind = m.get_type()
                    if kind == "MISSION_CURRENT":
                        self.seq = m.seq
                    elif kind == "NAMED_VALUE_INT" and m.name.rstrip("\x00") == "CTRL":
                        self.ctrl.setdefault(self.seq if phase is None else phase, set()).add(m.value)
                    elif kind == "STATUSTEXT" and m.text.startswith("Controller "):
                        self.engaged.append(m.text)
                    elif kind == "STATUSTEXT" and m.severity <= M.MAV_SEVERITY_WARNING and "Loop late" not in m.text:
                        self.warnings.append(m.text)


GPI_TEXT, TFL_TEXT, PID_TEXT = ("Controller gpi: GPI trajectory tracking", "Controller tfl: TFL path following",
                                "Controller pid: cascaded PID baseline")


@pytest.mark.parametrize("source", ["gps", "mocap"])
def test_the_commanders_own_flights_are_flown_and_reported_by_gpi_by_default(source) -> None:
    """Take-off, Hold, a goto (DO_REPOSITION), offboard, RTL and its landing: each flown by
    GPI with no parameter set, and the vehicle says so (CTRL 1) in each."""
    from quadsitl.commander.offboard import OffboardTarget
    from quadsitl.commander.state import Mode

    f = _Flight(source)
    es, c = f.es, f.c
    f.run(3.0, "idle")
    assert c.arm(es.t_us).ok and c.takeoff(es.t_us, 4.0).ok
    f.run(10.0, "takeoff")
    f.run(2.0, "hold")
    assert c.mode is Mode.HOLD
    assert c.reposition(es.t_us, (4.0, 2.0, -4.0), None, None).ok
    f.run(7.0, "goto")
    goto_err_m = math.dist(es.truth.pos_ned_m, (4.0, 2.0, -4.0))
    target = OffboardTarget(pos_ned_m=(4.0, -1.0, -5.0), yaw_rad=0.0)
    es.add_observer(20_000, lambda e: c.on_offboard_target(e.t_us, target))
    c.on_offboard_target(es.t_us, target)
    assert c.set_mode(Mode.OFFBOARD, es.t_us).ok
    f.run(7.0, "offboard")
    offboard_err_m = math.dist(es.truth.pos_ned_m, target.pos_ned_m)
    f.d.params.set("RTL_RETURN_ALT", 6.0)
    assert c.set_mode(Mode.RTL, es.t_us).ok
    f.run(40.0, "rtl", until=lambda: not c.armed)
    print(source, "goto", goto_err_m, "offboard", offboard_err_m, "landed at", es.truth.pos_ned_m, f.warnings)
    assert not c.armed and es.truth.on_ground
    for phase in ("takeoff", "hold", "goto", "offboard"):
        assert f.flown[phase] == {"gpi"} and f.ctrl[phase] == {1}, (phase, f.flown[phase], f.ctrl[phase])
    assert f.flown["rtl"] <= {"gpi", None} and f.ctrl["rtl"] == {1, -1}  # -1: disarmed on the ground
    assert f.ctrl["idle"] == {-1} and f.engaged == [GPI_TEXT] and not f.warnings, (f.engaged, f.warnings)
    # measured, true position (gps / mocap): the goto 0.16 / 0.0013 m, the offboard target
    # 0.12 / 0.0011 m after 7 s, landed 0.09 / 0.0005 m from home
    bound = {"gps": 0.45, "mocap": 0.004}[source]
    assert goto_err_m < bound and offboard_err_m < bound, (goto_err_m, offboard_err_m)
    assert math.hypot(*es.truth.pos_ned_m[:2]) < {"gps": 0.3, "mocap": 0.002}[source]


def test_the_link_loss_return_is_flown_and_reported_by_gpi_by_default() -> None:
    """A failsafe's own flight (GCS link lost: NAV_DLL_ACT 2, return and land) is the
    commander's like any other: GPI flies it, and the vehicle says so."""
    from quadsitl.commander.state import Mode

    f = _Flight("gps")
    es, c = f.es, f.c
    c.time_scale = 1.0  # link timers in simulated seconds here (lockstep: no wall clock to scale by)
    f.d.params.set("COM_DL_LOSS_T", 2.0)
    f.d.params.set("RTL_RETURN_ALT", 6.0)
    f.run(3.0, "idle")
    assert c.arm(es.t_us).ok and c.takeoff(es.t_us, 4.0).ok
    f.run(10.0, "takeoff")
    assert c.reposition(es.t_us, (5.0, 0.0, -4.0), None, None).ok
    f.run(6.0, "goto")
    f.run(3.0, "lost", gcs=False)
    assert c.mode is Mode.RTL, c.mode
    f.run(40.0, "return", until=lambda: not c.armed, gcs=False)
    assert not c.armed and es.truth.on_ground
    assert f.flown["lost"] == f.flown["return"] - {None} == {"gpi"} and f.ctrl["lost"] == {1}
    assert f.ctrl["return"] == {1, -1} and f.engaged == [GPI_TEXT]
    landed_m = math.hypot(*es.truth.pos_ned_m[:2])
    print("landed", landed_m, "m from home", f.warnings)
    assert landed_m < 0.5  # measured: 0.18 m (GPS)


MIXED = """
items:
  - takeoff: {alt_m: 3}
  - waypoint: {ned_m: [4, 0], alt_m: 3}
  - speed: {kind: ground, m_s: 2}
  - spline: {ned_m: [4, 0], alt_m: 3}
  - spline: {ned_m: [8, 3], alt_m: 3}
  - spline: {ned_m: [12, 0], alt_m: 3}
  - circle: {ned_m: [12, 3], alt_m: 3, radius_m: 3, direction: cw, turns: 1, start_bearing_deg: 270}
  - land: {}
"""


@pytest.mark.parametrize("source", ["gps", "mocap"])
def test_a_mission_of_every_kind_of_item_is_flown_and_reported_by_gpi_and_tfl_by_default(source, tmp_path) -> None:
    """A waypoint, a spline run, a one-turn circle (USER_1) from the run's end, and a landing:
    GPI the trajectories, TFL the paths, each reported while it flies its item."""
    from mission.formats import load_mission
    from quadsitl.commander.state import MissionState

    (tmp_path / "m.yaml").write_text(MIXED)
    f = _Flight(source)
    es, c = f.es, f.c
    c.set_mission(load_mission(tmp_path / "m.yaml").items, 0)
    f.run(3.0)
    assert c.arm(es.t_us).ok and c.start_mission(es.t_us).ok
    f.run(80.0, until=lambda: c.mission_state is MissionState.COMPLETE and not c.armed)
    print(source, "reported per item:", f.ctrl, "flown:", f.flown, f.engaged, f.warnings)
    assert c.mission_state is MissionState.COMPLETE and not c.armed
    # take-off and the waypoint: GPI; the run's knots and the circle: TFL (item 3, the run's
    # first knot, and item 6 the circle also see GPI bring the vehicle to the path's start)
    assert f.ctrl[1] == {1} and f.flown[1] == {"gpi"}
    assert f.ctrl[4] == f.ctrl[5] == {2} and f.flown[4] == f.flown[5] == {"tfl"}
    assert 2 in f.ctrl[6] and f.ctrl[6] <= {1, 2} and f.flown[6] <= {"gpi", "tfl"}
    assert 1 in f.ctrl[7] and f.ctrl[7] <= {1, 2, -1}
    assert f.engaged == [GPI_TEXT, TFL_TEXT, GPI_TEXT, TFL_TEXT, GPI_TEXT], f.engaged
    # the circle flown once round to its end and handed to GPI there: no tracking warning, no
    # item given up (a projection a lap off once made TFL fly 1.6 turns and GPI start 4 m off)
    assert not f.warnings, f.warnings
    landed_m = math.dist(es.truth.pos_ned_m[:2], (12.0, 0.0))
    print(source, "landed", landed_m, "m from the circle's end")
    assert landed_m < {"gps": 0.3, "mocap": 0.002}[source]  # measured: 0.096 / 0.0003 m
