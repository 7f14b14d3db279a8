"""GPI profile presets: a named base that the profile's own keys override."""

from __future__ import annotations

import pytest

from firmware_sim.profile import load_vehicle_profile
from firmware_sim.schema import SchemaError
from quadsitl.control.gpi import make
from quadsitl.control.gpi.design import PositionFeedback
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile

MODEL = vehicle_model_from_profile(load_vehicle_profile("iris"))


def test_gps_preset_feeds_back_the_filtered_position_at_low_bandwidth() -> None:
    ctrl = make(MODEL, {"preset": "gps"}, 0.002)
    assert ctrl.cfg.position_feedback is PositionFeedback.FILTERED
    assert ctrl.cfg.x.omega_rad_s == 3.0 and ctrl.cfg.reanchor_error_m == 2.0


def test_profile_keys_override_the_preset_key_by_key() -> None:
    ctrl = make(MODEL, {"preset": "gps", "x": {"omega_rad_s": 2.0}}, 0.002)
    assert ctrl.cfg.x.omega_rad_s == 2.0 and ctrl.cfg.x.rolloff_rad_s == 20.0
    assert ctrl.cfg.y.omega_rad_s == 3.0


def test_unknown_preset_is_refused_with_its_key() -> None:
    with pytest.raises(SchemaError) as info:
        make(MODEL, {"preset": "lidar"}, 0.002)
    assert info.value.key_path == "controller_profile.preset"
