"""World files (``quadsitl up --world``): the scenario format's wind and faults, same errors."""

from __future__ import annotations

from pathlib import Path

import pytest

from firmware_sim.bus import RotorThrustLoss, SensorDropout, SensorId, SensorSlow
from qsconfig import SchemaError
from quadsitl.scenario import load_scenario
from quadsitl.world import load_world

WORLD = """
wind:
  steady_ned_m_s: [0, 3, 0]
  gusts: [{start_s: 30, duration_s: 4, peak_ned_m_s: [2, 0, 0]}]
  dryden: {intensity_m_s: 0.5}
faults:
  - {kind: rotor_thrust_loss, rotor_index: 0, fraction: 0.2, start_s: 0}
  - {kind: sensor_dropout, sensor: position, start_s: 60, end_s: 70}
  - {kind: sensor_slow, sensor: baro, start_s: 5, rate_divisor: 4}
sensor_noise_scale: 0.5
"""


def _write(tmp_path: Path, name: str, text: str) -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p


def test_world_file_resolves(tmp_path) -> None:
    w = load_world(_write(tmp_path, "w.yaml", WORLD), n_rotors=4)
    assert w.wind.steady_ned_m_s == (0.0, 3.0, 0.0)
    assert w.wind.gusts[0].peak_ned_m_s == (2.0, 0.0, 0.0)
    assert w.wind.dryden is not None and w.wind.dryden.intensity_m_s == 0.5
    assert w.faults[0] == RotorThrustLoss(rotor_index=0, fraction=0.2, start_us=0)
    assert w.faults[1] == SensorDropout(sensor=SensorId.POSITION, start_us=60_000_000, end_us=70_000_000)
    assert w.faults[2] == SensorSlow(sensor=SensorId.BARO, start_us=5_000_000, rate_divisor=4)
    assert w.sensor_noise_scale == 0.5


@pytest.mark.parametrize("section", [
    "wind: {steady_ned_m_s: [0, 0]}",
    "wind: {gusts: [{start_s: 1, duration_s: 0, peak_ned_m_s: [1, 0, 0]}]}",
    "wind: {breeze: 3}",
    "faults: [{kind: rotor_thrust_loss, rotor_index: 7, fraction: 0.2}]",
    "faults: [{kind: sensor_dropout, sensor: lidar}]",
    "faults: [{kind: sensor_dropout}]",
    "faults: [{kind: sensor_melted, sensor: baro}]",
    "faults: [{kind: sensor_stuck, sensor: baro, start_s: 5, end_s: 2}]",
])
def test_bad_sections_fail_as_in_a_scenario(tmp_path, section) -> None:
    """The same section is refused by both loaders at the same key for the same reason."""
    world = _write(tmp_path, "w.yaml", section + "\n")
    scenario = _write(tmp_path, "s.yaml", "reference: {kind: hover, pos_ned_m: [0, 0, -1]}\n" + section + "\n")
    with pytest.raises(SchemaError) as in_world:
        load_world(world, n_rotors=4)
    with pytest.raises(SchemaError) as in_scenario:
        load_scenario(scenario)
    assert (in_world.value.key_path, in_world.value.reason) == (in_scenario.value.key_path, in_scenario.value.reason)
    assert in_world.value.source == str(world)


def test_world_file_errors_of_its_own(tmp_path) -> None:
    with pytest.raises(SchemaError, match="sensor_noise_scale"):
        load_world(_write(tmp_path, "w.yaml", "sensor_noise_scale: -1\n"), n_rotors=4)
    with pytest.raises(SchemaError, match="line"):
        load_world(_write(tmp_path, "w.yaml", "wind: [\n"), n_rotors=4)
    with pytest.raises(SchemaError, match="cannot read"):
        load_world(tmp_path / "absent.yaml", n_rotors=4)


def test_quadsitl_up_world_flag(tmp_path, capsys) -> None:
    """``quadsitl up --world``: a broken file is a clear error and exit 2; a good one runs."""
    import subprocess
    import sys

    from quadsitl.cli import main

    bad = _write(tmp_path, "bad.yaml", "faults: [{kind: rotor_thrust_loss, rotor_index: 9}]\n")
    argv = ["up", "--instance", "62", "--no-boot-targets", "--speed", "max", "--duration", "0.5", "--log-level", "ERROR"]
    # refused before anything starts: through the console script's function, in this process
    assert main([*argv, "--world", str(bad)]) == 2
    assert f"{bad}: faults[0].rotor_index: must be in [0, 3]" in capsys.readouterr().err
    cmd = [sys.executable, "-m", "quadsitl.cli", *argv]
    good = _write(tmp_path, "good.yaml", WORLD)
    r = subprocess.run(cmd + ["--world", str(good)], capture_output=True, text=True, timeout=60, check=False)
    assert r.returncode == 0, r.stderr
    assert "stopped at t=0.5 s" in r.stdout


def test_the_shipped_example_loads() -> None:
    example = Path(__file__).resolve().parents[2] / "mission" / "examples" / "worlds" / "windy.yaml"
    w = load_world(example, n_rotors=4)
    assert w.wind.steady_ned_m_s == (0.0, 2.0, 0.0)
    assert w.faults[0] == RotorThrustLoss(rotor_index=0, fraction=0.2, start_us=0)
