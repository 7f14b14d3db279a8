"""The daemon's controller profiles follow the vehicle's position sensor."""

from __future__ import annotations

from firmware_sim.bus import FixKind
from firmware_sim.profile import DragConfig
from quadsitl.params import ParamTable
from quadsitl.runtime.daemon import vehicle_controller_profile


def test_gpi_on_gps_starts_from_the_gps_preset_and_params_still_override() -> None:
    params = ParamTable()
    assert vehicle_controller_profile(params, "gpi", FixKind.GPS) == {"preset": "gps"}
    assert vehicle_controller_profile(params, "gpi", FixKind.MOCAP) == {}
    params.set("QS_GPI_W_XY", 2.5)
    cfg = vehicle_controller_profile(params, "gpi", FixKind.GPS)
    assert cfg["preset"] == "gps" and cfg["x"] == {"omega_rad_s": 2.5}
    assert vehicle_controller_profile(params, "pid", FixKind.GPS) == {}


def test_gpi_on_gps_feeds_forward_the_airframes_linear_drag() -> None:
    drag = DragConfig(linear_frd_n_s_m=(0.5, 0.6, 0.1), quadratic_frd_n_s2_m2=(0.03, 0.03, 0.1))
    cfg = vehicle_controller_profile(ParamTable(), "gpi", FixKind.GPS, drag)
    assert cfg == {"preset": "gps", "drag_ned_n_s_m": (0.55, 0.55, 0.1)}
    assert vehicle_controller_profile(ParamTable(), "gpi", FixKind.MOCAP, drag) == {}
    assert vehicle_controller_profile(ParamTable(), "pid", FixKind.GPS, drag) == {}
