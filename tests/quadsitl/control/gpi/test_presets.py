"""GPI profile presets: a named base that the profile's own keys override."""

from __future__ import annotations

import numpy as np
import pytest

from firmware_sim.profile import load_vehicle_profile
from qsconfig import SchemaError
from quadsitl.control.gpi import make
from quadsitl.control.gpi.config import Derivatives, PositionFeedback, inner_capped
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile

MODEL = vehicle_model_from_profile(load_vehicle_profile("iris"))


def test_gps_preset_feeds_back_the_fused_position_and_velocity() -> None:
    ctrl = make(MODEL, {"preset": "gps"}, 0.002)
    assert ctrl.cfg.position_feedback is PositionFeedback.FILTERED
    assert ctrl.cfg.derivatives is Derivatives.ESTIMATED and ctrl.injected is not None
    assert ctrl.cfg.x.omega_rad_s == 4.0 and ctrl.cfg.reanchor_error_m == 2.0
    # the gains are the 5th-order characteristic polynomial's, (s² + 2ζωs + ω²)(s + ω) with the
    # inner pair (s² + 2ζω_i s + ω_i²): x at ω_i = 5.5, z at 7 (AxisPoles.inner_rad_s), the real
    # pole at 2ω (AxisPoles.real_scale 2), each capped by the rotors' lag (inner_capped), with
    # the rate loop at 15 rad/s (at 25 its attitude mode rang with the real pole at 2ω)
    assert (ctrl.cfg.x.inner_rad_s, ctrl.cfg.z.inner_rad_s) == (5.5, 7.0)
    assert ctrl.cfg.x.real_scale == ctrl.cfg.z.real_scale == 2.0 and ctrl.cfg.rate_loop_rad_s == 15.0
    tau = max(max(r.time_constant_s, r.tau_down_s) for r in MODEL.rotors)
    capped = inner_capped(ctrl.cfg, tau)
    for axis, a in ((0, capped.x), (2, capped.z)):
        wi, rho = a.inner_rad_s, a.real_scale
        assert 1.0 < rho <= 2.0 and 4.0 <= wi <= 7.0
        want = np.polymul(np.polymul([1, 7.2, 16], [1, 1.8 * wi, wi * wi]), [1, 4 * rho])[1:][::-1]
        np.testing.assert_allclose(ctrl.injected[axis].k, want, rtol=0.03)  # δ-form gains: O(ωT) off


def test_profile_keys_override_the_preset_key_by_key() -> None:
    ctrl = make(MODEL, {"preset": "gps", "x": {"zeta": 0.7}}, 0.002)
    assert ctrl.cfg.x.zeta == 0.7 and ctrl.cfg.x.omega_rad_s == 4.0
    assert ctrl.cfg.y.zeta == 0.9


def test_unknown_preset_is_refused_with_its_key() -> None:
    with pytest.raises(SchemaError) as info:
        make(MODEL, {"preset": "lidar"}, 0.002)
    assert info.value.key_path == "controller_profile.preset"


@pytest.mark.parametrize(("tau_s", "inner_xy", "inner_z", "real"),
                         [(0.02, 5.5, 7.0, 8.0), (0.04, 5.0, 5.0, 7.5), (0.06, 4.0, 4.0, 5.0), (0.1, 4.0, 4.0, 4.0)])
def test_inner_pair_is_capped_by_the_rotor_lag(tau_s, inner_xy, inner_z, real) -> None:
    # slower rotors: ω_i ≤ inner_lag_product / τ (0.2), the real pole (2ω asked here) ≤
    # real_lag_product / τ (0.3), never below ω (4 rad/s)
    import dataclasses

    prof = load_vehicle_profile("iris")
    rotors = tuple(dataclasses.replace(r, time_constant_s=tau_s, time_constant_down_s=None) for r in prof.rotors)
    prof2 = {"preset": "gps", "x": {"real_scale": 2.0}, "z": {"real_scale": 2.0}}
    ctrl = make(vehicle_model_from_profile(dataclasses.replace(prof, rotors=rotors, layout=None)), prof2, 0.002)
    for axis, wi in ((0, inner_xy), (2, inner_z)):
        want = np.polymul(np.polymul([1, 7.2, 16], [1, 1.8 * wi, wi * wi]), [1, real])[1:][::-1]
        np.testing.assert_allclose(ctrl.injected[axis].k, want, rtol=0.03)
