"""The daemon's controller profiles follow the vehicle's position sensor."""

from __future__ import annotations

from firmware_sim.bus import FixKind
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
