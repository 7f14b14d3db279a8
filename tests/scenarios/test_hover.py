"""Headless flights of the shipped example scenarios with the baseline controller."""

from __future__ import annotations

import dataclasses
import json
import subprocess
import sys
from pathlib import Path

import pytest

from quadsitl.cli import main
from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "mission" / "examples"


def _fly(name: str, **overrides) -> tuple[dict, object]:
    sc = load_scenario(EXAMPLES / name)
    if overrides:
        sc = dataclasses.replace(sc, **overrides)
    flight = build_flight(sc)
    return fly(flight), flight


def test_hover_takes_off_from_the_ground_and_holds() -> None:
    # Given the vehicle resting on the ground, when the PID is asked to hover 2 m up,
    # then it lifts off and holds the point (GPS noise, light wind) without crashing.
    # Flown by the README's `quadsitl fly mission/examples/hover.yaml --json`, as written.
    out = subprocess.run([sys.executable, "-m", "quadsitl", "fly", "mission/examples/hover.yaml", "--json"],
                         capture_output=True, text=True, timeout=120, check=False, cwd=ROOT)
    assert out.returncode == 0, out.stderr
    metrics = json.loads(out.stdout)  # one JSON object, nothing else on stdout
    for key in ("rms_pos_err_m", "max_pos_err_m", "final_pos_err_m", "sim_s", "wall_s",
                "real_time_factor", "crashed", "controller", "seed"):
        assert key in metrics
    assert metrics["controller"] == "pid" and metrics["seed"] == 1  # the file's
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


def test_fly_cli_overrides_the_controller_and_the_seed(capsys) -> None:
    # the README's `quadsitl fly mission/examples/step.yaml --controller gpi --seed 7`, as written
    # (through the console script's function)
    assert main(["fly", str(EXAMPLES / "step.yaml"), "--controller", "gpi", "--seed", "7"]) == 0
    out = capsys.readouterr().out
    assert out.startswith("step: controller gpi, seed 7, 20.0 s simulated in "), out
    table = dict(line.split() for line in out.splitlines()[1:])
    assert table["crashed"] == "False"
    # flown: final 0.033 m, RMS 0.154 m (the step itself), max 0.211 m
    assert float(table["final_pos_err_m"]) < 0.1 and float(table["rms_pos_err_m"]) < 0.45


def test_fly_cli_refuses_a_bad_scenario_with_the_key_path(tmp_path, capsys) -> None:
    # through the console script's function (a process of its own only added its start-up)
    sc = tmp_path / "bad.yaml"
    sc.write_text("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nduration_s: fast\n")
    assert main(["fly", str(sc), "--json"]) == 2
    out = capsys.readouterr()
    assert "duration_s" in out.err and "must be a number" in out.err
    assert out.out == ""  # --json: nothing on stdout but a result
