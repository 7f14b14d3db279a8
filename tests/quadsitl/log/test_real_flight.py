"""A real (short) flight of the TFL paper scenario recorded to .rrd and .npz, read back and
reported: the loggers against the actual runtime, simulator and TFL controller."""

from __future__ import annotations

import dataclasses
from pathlib import Path

import numpy as np
import pytest

from quadsitl.log.figures import fig3_data, write_report
from quadsitl.log.readers import load_any, rrd_entities
from quadsitl.log.rerun_log import RerunLogger, airframe_from, open_recording
from quadsitl.log.series import SeriesRecorder

ROOT = Path(__file__).resolve().parents[3]
SCENARIO = ROOT / "mission" / "examples" / "tfl-paper.yaml"
PERIOD_US = 20_000
DURATION_S = 2.0


@pytest.fixture(scope="module")
def recorded(tmp_path_factory):
    from quadsitl.runtime.flight import build_flight, fly
    from quadsitl.scenario import load_scenario

    tmp = tmp_path_factory.mktemp("flight")
    scenario = dataclasses.replace(load_scenario(SCENARIO), duration_s=DURATION_S)
    flight = build_flight(scenario)
    logger = RerunLogger(open_recording(rrd_path=tmp / "f.rrd"), airframe=airframe_from(scenario.vehicle))
    logger.attach(flight.es, PERIOD_US)
    series = SeriesRecorder().attach(flight.es, PERIOD_US)
    metrics = fly(flight)
    logger.close(meta=metrics)
    series.save(tmp / "f.npz", meta=metrics)
    return tmp, scenario, metrics


def test_rrd_of_a_real_flight_has_every_entity_at_the_logging_rate(recorded):
    tmp, scenario, _ = recorded
    ents = rrd_entities(tmp / "f.rrd")
    rows = round(DURATION_S * 1e6) // PERIOD_US
    for e in ("/world/vehicle", "/world/vehicle/thrust", "/plots/position/north", "/plots/thrust/rotors",
              "/plots/signals/eta12_speed_m_s", "/plots/signals/xi_transverse_1_m"):
        # TFL publishes its signals from its first step on (the observer at t = 0 may precede it)
        assert ents[e]["rows"] in (rows, rows - 1), e
    assert ents["/world/vehicle"]["rows"] == rows
    assert ents["/world/reference/path"]["static_rows"] == 1
    assert ents["/world/vehicle/airframe/rotors"]["static_rows"] == 1
    assert len(scenario.vehicle.rotors) == 4


def test_rrd_and_npz_of_the_same_flight_agree(recorded):
    tmp, _, metrics = recorded
    a, b = load_any(tmp / "f.rrd"), load_any(tmp / "f.npz")
    assert len(a) == len(b) == round(DURATION_S * 1e6) // PERIOD_US
    np.testing.assert_allclose(a.pos_ned_m, b.pos_ned_m, atol=1e-12)
    np.testing.assert_allclose(a.rotor_thrust_n, b.rotor_thrust_n, atol=1e-12)
    np.testing.assert_allclose(a.signals["eta12_speed_m_s"], b.signals["eta12_speed_m_s"], equal_nan=True)
    assert a.meta["scenario"] == b.meta["scenario"] == "tfl-paper"
    assert a.meta["rms_transverse_err_m"] == pytest.approx(metrics["rms_transverse_err_m"])


def test_report_of_the_tfl_flight_draws_fig3_from_tfl_signals(recorded):
    tmp, _, _ = recorded
    s = load_any(tmp / "f.npz")
    got = fig3_data(s)
    assert got is not None and got[4] is True  # η₁₂, η₂₁ from TFL itself, not reconstructed
    names = {p.name for p in write_report(s, tmp / "report")}
    assert {"path3d.png", "position_errors.png", "tfl_fig3.png", "thrust.png", "attitude.png",
            "summary.md", "summary.png"} <= names
