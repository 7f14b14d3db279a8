"""The daemon's controller profiles follow the vehicle's position sensor."""

from __future__ import annotations

import dataclasses

from firmware_sim.bus import FixKind
from firmware_sim.profile import load_vehicle_profile
from quadsitl.params import ParamTable
from quadsitl.runtime.daemon import vehicle_controller_profile
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile


def test_gpi_on_gps_starts_from_the_gps_preset_and_params_still_override() -> None:
    params = ParamTable()
    assert vehicle_controller_profile(params, "gpi", FixKind.GPS) == {"preset": "gps"}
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
    assert cfg == {"preset": "gps", "drag_ned_n_s_m": (0.55, 0.55, 0.1)}
    assert vehicle_controller_profile(ParamTable(), "gpi", FixKind.MOCAP, model) == {}
    assert vehicle_controller_profile(ParamTable(), "pid", FixKind.GPS, model) == {}
    # a model without drag adds no feed-forward
    no_drag = dataclasses.replace(model, linear_drag_frd_n_s_m=(0.0, 0.0, 0.0))
    assert vehicle_controller_profile(ParamTable(), "gpi", FixKind.GPS, no_drag) == {"preset": "gps"}
