"""The one rule for a profile's ``preset:`` (control/presets.py), as both paper controllers apply it."""

from __future__ import annotations

import pytest

from firmware_sim.profile import load_vehicle_profile
from qsconfig import SchemaError
from quadsitl.control import gpi, tfl
from quadsitl.control.presets import with_preset
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile

MODEL = vehicle_model_from_profile(load_vehicle_profile("iris"))
TABLE = {"gps": {"x": {"omega_rad_s": 4.0, "zeta": 0.9}, "rate": 15.0}}


def test_profile_keys_go_over_the_preset_and_nested_mappings_merge_key_by_key() -> None:
    out = with_preset({"preset": "gps", "x": {"zeta": 0.7}, "rate": 20.0, "extra": 1}, TABLE)
    assert out == {"x": {"omega_rad_s": 4.0, "zeta": 0.7}, "rate": 20.0, "extra": 1}
    assert TABLE["gps"]["x"] == {"omega_rad_s": 4.0, "zeta": 0.9}  # the table is not mutated


def test_a_profile_without_a_preset_is_passed_as_is() -> None:
    cfg = {"rate": 3.0}
    assert with_preset(cfg, TABLE) is cfg


@pytest.mark.parametrize("make", [gpi.make, tfl.make])
@pytest.mark.parametrize("name", ["lidar", 3])
def test_an_unknown_preset_is_refused_by_either_controller_with_its_key(make, name) -> None:
    with pytest.raises(SchemaError) as info:
        make(MODEL, {"preset": name}, 0.002)
    assert info.value.key_path == "controller_profile.preset"


def test_tfl_gps_preset_holds_the_observer_and_the_profile_overrides_it() -> None:
    assert tfl.make(MODEL, {"preset": "gps"}, 0.002).cfg.observer_fix_hold_s == 0.5
    assert tfl.make(MODEL, {"preset": "gps", "observer_fix_hold_s": 0.2}, 0.002).cfg.observer_fix_hold_s == 0.2
    assert tfl.make(MODEL, {}, 0.002).cfg.observer_fix_hold_s == 0.0
