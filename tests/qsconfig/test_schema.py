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
    count: int = 0
    armed: bool = False
    extra: dict | str = "none"


GOOD = {"mass_kg": 1, "rotors": [{"pos_frd_m": [0.3, 0, 0], "spin": "ccw"}]}


def test_builds_nested_typed_dataclasses() -> None:
    v = from_mapping(Vehicle, GOOD)
    assert v.mass_kg == 1.0 and isinstance(v.mass_kg, float)
    assert v.rotors[0].spin is Spin.CCW and v.rotors[0].max_thrust_n == 8.0
    assert v.rotors[0].pos_frd_m == (0.3, 0.0, 0.0) and isinstance(v.rotors[0].pos_frd_m, tuple)
    assert from_mapping(Vehicle, {**GOOD, "count": 2, "armed": True, "extra": {"a": [1]}}).extra == {"a": [1]}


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
        # YAML scalars are not coerced into one another: no "1.5" or true for a number
        ({**GOOD, "mass_kg": "1.5"}, "mass_kg", "must be a number, got '1.5'"),
        ({**GOOD, "mass_kg": True}, "mass_kg", "must be a number, got True"),
        ({**GOOD, "mass_kg": float("inf")}, "mass_kg", "must be finite"),
        ({**GOOD, "name": 3}, "name", "must be a string, got 3"),
        ({**GOOD, "rotors": {"pos_frd_m": [0, 0, 0]}}, "rotors", "must be a list"),
        ({**GOOD, "rotors": [{"pos_frd_m": [0, 0, 0, 0], "spin": "cw"}]}, "rotors[0].pos_frd_m", "3 elements, got 4"),
        ({**GOOD, "rotors": [{"pos_frd_m": [[0], 0, 0], "spin": "cw"}]}, "rotors[0].pos_frd_m[0]", "must be a number"),
        ({**GOOD, "rotors": [{"pos_frd_m": [0, 0, 0], "spin": "cw", "mass": 1}]}, "rotors[0].mass",
         "unknown key (allowed: pos_frd_m, spin, max_thrust_n)"),
        ({**GOOD, "count": 1.0}, "count", "must be an integer, got 1.0"),
        ({**GOOD, "count": True}, "count", "must be an integer, got True"),
        ({**GOOD, "armed": 1}, "armed", "must be true or false, got 1"),
        ({**GOOD, "extra": 5}, "extra", "must be a mapping or a string, got 5"),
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


def test_a_file_that_is_not_text_names_the_file(tmp_path) -> None:
    f = tmp_path / "bin.yaml"
    f.write_bytes(b"mass_kg: \xff\xfe\n")
    with pytest.raises(SchemaError) as info:
        load_file(Vehicle, f)
    assert info.value.source == str(f) and "UTF-8" in info.value.reason
