"""The daemon's controllers: all built, flown as QS_CTRL says, reported on the wire, and gains
that do not build refused where they are set (in process, lockstep, no sockets)."""

from __future__ import annotations

import dataclasses
import json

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


def test_every_controller_is_built_and_the_pid_is_the_default_until_the_envelope_is_flown() -> None:
    d = Daemon(CFG)
    assert set(d.es.stack.controllers) == {"pid", "gpi", "tfl"}
    assert d.params.controller_choice() == "pid" and d.params.controller_choice("QS_CTRL_GND") == "pid"


def _paper(d: Daemon) -> Daemon:
    """The paper controllers chosen (QS_CTRL 3, QS_CTRL_GND 3), as a user sets them."""
    d.params.set("QS_CTRL", 3)
    d.params.set("QS_CTRL_GND", 3)
    return d


def test_take_off_is_flown_and_reported_by_gpi_then_pid_when_qs_ctrl_says_so() -> None:
    d = _paper(Daemon(CFG))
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
