"""Vehicle profiles: the shipped ones load with the paper's numbers; bad files name the key path."""

from __future__ import annotations

import dataclasses
import math
from pathlib import Path

import pytest
import yaml

from firmware_sim.bus import FixKind
from firmware_sim.profile import BUILTIN_PROFILES, VehicleProfile, builtin_profile_path, load_vehicle_profile
from firmware_sim.rotors import Spin
from qsconfig import SchemaError


def test_tfl_paper_profile_has_section_vi_numbers() -> None:
    p = load_vehicle_profile("tfl-paper")
    assert (p.mass_kg, p.gravity_m_s2, p.arm_length_m) == (1.0, 9.8, 0.3)
    assert p.inertia_kg_m2 == ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))
    assert [r.pos_frd_m for r in p.rotors] == [(0.3, 0, 0), (0, 0.3, 0), (-0.3, 0, 0), (0, -0.3, 0)]
    assert [r.spin for r in p.rotors] == [Spin.CCW, Spin.CW, Spin.CCW, Spin.CW]
    # flyable: thrust-to-weight well above 1
    assert sum(r.max_thrust_n for r in p.rotors) > 2.0 * p.weight_n


def test_iris_profile_is_a_real_airframe_with_its_source() -> None:
    p = load_vehicle_profile("iris")
    assert 1.0 <= p.mass_kg <= 2.0
    assert p.inertia_kg_m2[0][0] == 0.029125 and p.inertia_kg_m2[2][2] == 0.055225
    assert "iris.sdf" in p.source
    r = p.rotors[0]
    # max thrust = motorConstant · maxRotVelocity²
    assert r.max_thrust_n == pytest.approx(5.84e-6 * 1100.0 ** 2, rel=1e-4)
    assert (r.time_constant_s, r.tau_down_s, r.torque_per_thrust_m) == (0.0125, 0.025, 0.06)


@pytest.mark.parametrize("name", BUILTIN_PROFILES)
def test_profile_exposes_everything_the_controller_model_needs(name: str) -> None:
    p = load_vehicle_profile(name)
    assert builtin_profile_path(name).is_file()
    assert p.max_tilt_rad == pytest.approx(math.radians(p.max_tilt_deg))
    for r in p.rotors:
        assert r.yaw_torque_sign in (-1, 1)
        for attr in ("pos_frd_m", "torque_per_thrust_m", "min_thrust_n", "max_thrust_n",
                     "time_constant_s"):
            getattr(r, attr)
    assert len(p.inertia_kg_m2) == 3 and all(len(row) == 3 for row in p.inertia_kg_m2)
    assert p.sensors.position().kind in (FixKind.GPS, FixKind.MOCAP)
    # dataclasses.replace round-trips (layout-generated rotors included)
    assert dataclasses.replace(p, mass_kg=p.mass_kg) == p


def _write(tmp_path: Path, data) -> Path:
    path = tmp_path / "v.yaml"
    path.write_text(data if isinstance(data, str) else yaml.safe_dump(data))
    return path


def _iris_raw() -> dict:
    return yaml.safe_load(builtin_profile_path("iris").read_text())


def _mutate(path_keys, value):
    raw = _iris_raw()
    node = raw
    for k in path_keys[:-1]:
        node = node[k]
    node[path_keys[-1]] = value
    return raw


@pytest.mark.parametrize(
    ("raw", "key_path", "fragment"),
    [
        (_mutate(["vehicle", "masss_kg"], 1.0), "vehicle.masss_kg", "unknown key"),
        (_mutate(["vehicle", "mass_kg"], -1.0), "vehicle", "mass_kg: must be > 0"),
        (_mutate(["vehicle", "mass_kg"], "heavy"), "vehicle.mass_kg", "must be a number"),
        (_mutate(["vehicle", "rotors", 2, "max_thrust_n"], -3.0), "vehicle.rotors[2]", "max_thrust_n: must be > 0"),
        (_mutate(["vehicle", "rotors", 1, "spin"], "up"), "vehicle.rotors[1].spin", "one of"),
        (_mutate(["vehicle", "inertia_kg_m2"], [[1, 0.5, 0], [0, 1, 0], [0, 0, 1]]), "vehicle", "symmetric"),
        (_mutate(["vehicle", "inertia_kg_m2"], [[1, 0], [0, 1]]), "vehicle.inertia_kg_m2", "3 elements"),
        (_mutate(["vehicle", "max_tilt_deg"], 95.0), "vehicle", "max_tilt_deg"),
        (_mutate(["vehicle", "sensors", "imu", "rate_hz"], 0.0), "vehicle.sensors.imu", "rate_hz: must be > 0"),
        (_mutate(["vehicle", "sensors", "gps", "dropout_probability"], 1.5), "vehicle.sensors.gps",
         "dropout_probability"),
        (_mutate(["vehicle", "rotors"], []), "vehicle", "at least 3 rotors"),
        ({"vehicle": {"name": "x", "mass_kg": 100.0, "inertia_kg_m2": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                      "layout": {"kind": "plus", "arm_length_m": 0.3, "max_thrust_n": 1.0}}},
         "vehicle", "exceed the weight"),
        ({"vehicel": {}}, "vehicle", "is required"),
        ({"vehicle": {"name": "x", "mass_kg": 1.0, "inertia_kg_m2": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                      "layout": {"kind": "x", "arm_length_m": 0.3, "max_thrust_n": 5.0,
                                 "time_constant_s": -0.1}}},
         "vehicle.layout", "time_constant_s: must be > 0"),
        ({"vehicle": {"name": "x", "mass_kg": 1.0, "inertia_kg_m2": [[1, 0, 0], [0, 1, 0], [0, 0, 1]],
                      "layout": {"kind": "hex", "arm_length_m": 0.3, "max_thrust_n": 5.0}}},
         "vehicle.layout.kind", "one of"),
    ],
)
def test_bad_profile_names_key_path(tmp_path: Path, raw, key_path: str, fragment: str) -> None:
    path = _write(tmp_path, raw)
    with pytest.raises(SchemaError) as info:
        load_vehicle_profile(path)
    assert info.value.key_path == key_path
    assert fragment in info.value.reason
    assert str(path) in str(info.value)


def test_broken_yaml_reports_the_line(tmp_path: Path) -> None:
    path = _write(tmp_path, "vehicle:\n  name: x\n  mass_kg: [1.0\n  inertia_kg_m2: 3\n")
    with pytest.raises(SchemaError) as info:
        load_vehicle_profile(path)
    assert "YAML syntax error" in info.value.reason and info.value.key_path.startswith("line ")


def test_unknown_builtin_and_missing_file_are_schema_errors(tmp_path: Path) -> None:
    with pytest.raises(SchemaError, match="cannot read file"):
        load_vehicle_profile(tmp_path / "nope.yaml")
    with pytest.raises(SchemaError, match="unknown builtin"):
        builtin_profile_path("x9000")


def test_degrees_in_files_become_radians_once(tmp_path: Path) -> None:
    raw = _mutate(["vehicle", "max_tilt_deg"], 30.0)
    p = load_vehicle_profile(_write(tmp_path, raw))
    assert p.max_tilt_rad == pytest.approx(math.pi / 6)
    assert isinstance(p, VehicleProfile)
