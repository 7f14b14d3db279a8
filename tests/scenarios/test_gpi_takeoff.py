"""Take-off from the ground into the helix with the GPI: no thrust jump, then tracking."""

from __future__ import annotations

from pathlib import Path

import pytest

from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

SCENARIO = Path(__file__).resolve().parents[2] / "mission" / "examples" / "gpi-takeoff-helix.yaml"


@pytest.mark.timeout(120)
def test_takeoff_into_helix_without_a_thrust_jump():
    flight = build_flight(load_scenario(SCENARIO))
    weight = flight.model.weight_n
    seen = {"last": None, "max_jump": 0.0, "lifted": False}

    def watch(es):
        thrust = es.last_output.wrench.thrust_n
        if seen["last"] is not None:
            seen["max_jump"] = max(seen["max_jump"], abs(thrust - seen["last"]))
        seen["last"] = thrust
        seen["lifted"] = seen["lifted"] or es.truth.pos_ned_m[2] < -0.5

    flight.es.add_observer(2000, watch)  # every controller tick (500 Hz)
    m = fly(flight)
    assert not m["crashed"]
    assert seen["lifted"]
    assert seen["max_jump"] <= 0.10 * weight, seen["max_jump"] / weight
    assert m["rms_pos_err_m"] <= 0.005  # flown: 1.73 mm RMS


@pytest.mark.timeout(120)
def test_takeoff_into_helix_on_gps_with_the_gps_profile():
    flight = build_flight(load_scenario(SCENARIO.with_name("gpi-takeoff-helix-gps.yaml")))
    m = fly(flight)
    assert not m["crashed"]
    assert m["rms_pos_err_m"] <= 0.3  # flown: 0.147 m RMS on GPS
