"""The daemon's controller profiles follow the vehicle's position sensor."""

from __future__ import annotations

import dataclasses

from firmware_sim.bus import FixKind
from firmware_sim.profile import load_vehicle_profile
from quadsitl.control.gpi import drag_ned_feedforward, gps_profile
from quadsitl.control.registry import make_controller
from quadsitl.params import ParamTable
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile
from quadsitl.runtime.wiring import vehicle_controller_profile


def test_gpi_on_gps_flies_its_gps_profile_and_params_still_override() -> None:
    params = ParamTable()
    assert vehicle_controller_profile(params, "gpi", FixKind.GPS) == gps_profile(None)
    assert gps_profile(None)["preset"] == "gps"
    assert vehicle_controller_profile(params, "gpi", FixKind.MOCAP) == {}
    params.set("QS_GPI_W_XY", 2.5)
    cfg = vehicle_controller_profile(params, "gpi", FixKind.GPS)
    assert cfg["preset"] == "gps" and cfg["x"] == {"omega_rad_s": 2.5}
    assert vehicle_controller_profile(params, "pid", FixKind.GPS) == {}


def test_gpi_on_gps_feeds_forward_the_airframes_linear_drag() -> None:
    p = load_vehicle_profile("iris")
    p = dataclasses.replace(p, drag=dataclasses.replace(p.drag, linear_frd_n_s_m=(0.5, 0.6, 0.1)))
    model = vehicle_model_from_profile(p)  # what the stack believes: the profile's drag
    assert model.linear_drag_frd_n_s_m == (0.5, 0.6, 0.1)
    cfg = vehicle_controller_profile(ParamTable(), "gpi", FixKind.GPS, model)
    assert "drag_ned_n_s_m" not in cfg  # GPI's default: the model's drag, per NED axis
    assert drag_ned_feedforward(model) == (0.55, 0.55, 0.1)
    per_kg = make_controller("gpi", model, cfg, 0.002).drag_per_kg
    assert per_kg == tuple(d / model.mass_kg for d in (0.55, 0.55, 0.1))
    # a model without drag feeds none forward
    no_drag = dataclasses.replace(model, linear_drag_frd_n_s_m=(0.0, 0.0, 0.0))
    assert make_controller("gpi", no_drag, cfg, 0.002).drag_per_kg == (0.0, 0.0, 0.0)


def test_tfl_on_gps_flies_its_gps_preset_and_params_still_override() -> None:
    model = vehicle_model_from_profile(load_vehicle_profile("iris"))
    params = ParamTable()
    assert vehicle_controller_profile(params, "tfl", FixKind.MOCAP) == {}
    cfg = vehicle_controller_profile(params, "tfl", FixKind.GPS)
    assert cfg == {"preset": "gps"}
    ctrl = make_controller("tfl", model, cfg, 0.002)
    assert ctrl.cfg.observer_fix_hold_s == 0.5  # the preset's: the observer held through a dropout
    assert make_controller("tfl", model, {}, 0.002).cfg.observer_fix_hold_s == 0.0
    # a profile key overrides the preset's
    assert make_controller("tfl", model, {"preset": "gps", "observer_fix_hold_s": 0.2}, 0.002).cfg.observer_fix_hold_s == 0.2
