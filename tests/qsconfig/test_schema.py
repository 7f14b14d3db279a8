"""The configuration loader: typed values, and errors that name the key path."""

from __future__ import annotations

import enum
from dataclasses import dataclass

import pytest

from qsconfig import SchemaError, from_mapping, load_file


class Spin(enum.Enum):
    CW = "cw"
    CCW = "ccw"


@dataclass(frozen=True, slots=True, kw_only=True)
class Rotor:
    pos_frd_m: tuple[float, float, float]
    spin: Spin
    max_thrust_n: float = 8.0

    def __post_init__(self) -> None:
        if self.max_thrust_n <= 0:
            raise ValueError("max_thrust_n: must be > 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class Vehicle:
    mass_kg: float
    rotors: tuple[Rotor, ...]
    name: str | None = None


GOOD = {"mass_kg": 1, "rotors": [{"pos_frd_m": [0.3, 0, 0], "spin": "ccw"}]}


def test_builds_nested_typed_dataclasses() -> None:
    v = from_mapping(Vehicle, GOOD)
    assert v.mass_kg == 1.0 and isinstance(v.mass_kg, float)
    assert v.rotors[0].spin is Spin.CCW and v.rotors[0].max_thrust_n == 8.0


@pytest.mark.parametrize(
    ("data", "key_path", "fragment"),
    [
        ({**GOOD, "mass": 1}, "mass", "unknown key"),
        ({"rotors": []}, "mass_kg", "required"),
        ({**GOOD, "mass_kg": "heavy"}, "mass_kg", "must be a number"),
        ({**GOOD, "mass_kg": float("nan")}, "mass_kg", "finite"),
        ({**GOOD, "rotors": [{"pos_frd_m": [0, 0], "spin": "ccw"}]}, "rotors[0].pos_frd_m", "3 elements"),
        ({**GOOD, "rotors": [{"pos_frd_m": [0, 0, 0], "spin": "up"}]}, "rotors[0].spin", "one of"),
        ({**GOOD, "rotors": [{"pos_frd_m": [0, 0, 0], "spin": "cw", "max_thrust_n": -1}]},
         "rotors[0]", "must be > 0"),
    ],
)
def test_bad_values_name_their_key_path(data, key_path, fragment) -> None:
    with pytest.raises(SchemaError) as info:
        from_mapping(Vehicle, data)
    assert info.value.key_path == key_path
    assert fragment in str(info.value)


def test_broken_yaml_reports_the_line(tmp_path) -> None:
    f = tmp_path / "bad.yaml"
    f.write_text("vehicle:\n  mass_kg: 1\n  rotors: [\n")
    with pytest.raises(SchemaError) as info:
        load_file(Vehicle, f, key="vehicle")
    assert "line" in info.value.key_path and "YAML syntax" in info.value.reason
