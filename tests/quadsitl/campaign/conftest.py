"""A tiny campaign for the tests: short flights, two parts, every kind of dimension."""

from __future__ import annotations

from pathlib import Path

import pytest

TINY = """
name: tiny
sampler_seed: 3
n_samples: 2
base:
  vehicle: iris
  vehicle_overrides: {sensors: {position_source: mocap}}
  controller: pid
  reference: {kind: hover, pos_ned_m: [0.0, 0.0, -2.0]}
  start: {pos_ned_m: [0.0, 0.0, -2.0]}
  duration_s: 2.0
dimensions:
  wind.steady_ned_m_s: {generate: vector, horizontal: [0.0, 2.0], vertical: [0.0, 0.0]}
  model_error.mass_scale: {uniform: [0.97, 1.03]}
  vehicle_overrides.sensors.imu.gyro_noise_density_rad_s_rthz: {times: {log_uniform: [0.5, 2.0]}}
parts:
  - name: traj
    controllers: [pid, gpi]
    dimensions:
      reference: {generate: trajectory, families: [circle, figure8], takeoff: 0.0, settle_s: 0.5}
  - name: path
    controllers: [pid, tfl]
    n_samples: 1
    dimensions:
      reference: {generate: path, families: [circle], takeoff: 0.0, duration_s: 2.0, settle_s: 0.5}
"""


@pytest.fixture
def tiny_campaign(tmp_path: Path) -> Path:
    p = tmp_path / "tiny.yaml"
    p.write_text(TINY)
    return p


def write_campaign(tmp_path: Path, text: str, name: str = "c.yaml") -> Path:
    p = tmp_path / name
    p.write_text(text)
    return p
