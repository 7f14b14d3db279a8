"""Headless flights of the shipped example scenarios with the baseline controller."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "mission" / "examples"


def _fly(name: str, **overrides) -> tuple[dict, object]:
    sc = load_scenario(EXAMPLES / name)
    if overrides:
        sc = dataclasses.replace(sc, **overrides)
    flight = build_flight(sc)
    return fly(flight), flight


def test_hover_takes_off_from_the_ground_and_holds() -> None:
    # Given the vehicle resting on the ground, when the PID is asked to hover 2 m up,
    # then it lifts off and holds the point (GPS noise, light wind) without crashing.
    metrics, _ = _fly("hover.yaml")
    assert metrics["crashed"] is False
    # flown: RMS 0.103 m, final height 0.033 m off (lockstep, seeded: bit for bit each run)
    assert metrics["rms_pos_err_m"] < 0.3
    assert abs(metrics["final_pos_ned_m"][2] - (-2.0)) < 0.1
    assert metrics["sim_s"] == pytest.approx(20.0)


def test_step_north_settles_on_the_target() -> None:
    metrics, _ = _fly("step.yaml")
    assert metrics["crashed"] is False
    # flown: 0.114 m from the target at the end, 0.111 m of it north
    assert metrics["final_pos_err_m"] < 0.35
    assert abs(metrics["final_pos_ned_m"][0] - 5.0) < 0.35


def _truth_trace(seed: int) -> list[tuple]:
    sc = dataclasses.replace(load_scenario(EXAMPLES / "hover.yaml"), duration_s=3.0, seed=seed)
    flight = build_flight(sc)
    trace: list[tuple] = []
    flight.es.add_observer(20_000, lambda es: trace.append(es.truth.pos_ned_m + es.truth.q_ned_frd))
    fly(flight)
    return trace


def test_same_seed_is_bit_identical_and_another_seed_differs() -> None:
    a, b, c = _truth_trace(5), _truth_trace(5), _truth_trace(6)
    assert len(a) == 150
    assert a == b
    assert a != c


def test_fly_cli_prints_one_json_object(tmp_path) -> None:
    sc = tmp_path / "short.yaml"
    sc.write_text((EXAMPLES / "hover.yaml").read_text().replace("duration_s: 20.0", "duration_s: 2.0"))
    out = subprocess.run(
        [sys.executable, "-m", "quadsitl.cli", "fly", str(sc), "--json", "--seed", "3"],
        capture_output=True, text=True, timeout=120, check=False,
    )
    assert out.returncode == 0, out.stderr
    m = json.loads(out.stdout)
    for key in ("rms_pos_err_m", "max_pos_err_m", "final_pos_err_m", "sim_s", "wall_s",
                "real_time_factor", "crashed", "controller", "seed"):
        assert key in m
    assert m["seed"] == 3 and m["controller"] == "pid" and m["sim_s"] == pytest.approx(2.0)


def test_fly_cli_refuses_a_bad_scenario_with_the_key_path(tmp_path) -> None:
    sc = tmp_path / "bad.yaml"
    sc.write_text("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nduration_s: fast\n")
    out = subprocess.run(
        [sys.executable, "-m", "quadsitl.cli", "fly", str(sc), "--json"],
        capture_output=True, text=True, timeout=60, check=False,
    )
    assert out.returncode == 2
    assert "duration_s" in out.stderr and "must be a number" in out.stderr
