"""The controller's VehicleModel from a simulator profile, with the scenario's model error.

The one place where what the stack *believes* is derived from what the simulator *is*: a
scenario can make the model wrong on purpose (mass, inertia, arm length), as the papers'
robustness tests do.
"""

from __future__ import annotations

from firmware_sim.profile import VehicleProfile
from quadsitl.control.model import RotorModel, VehicleModel
from quadsitl.scenario import ModelError


def vehicle_model_from_profile(
    profile: VehicleProfile, error: ModelError = ModelError()
) -> VehicleModel:
    j = profile.inertia_kg_m2
    s = error.inertia_scale
    rotors = tuple(
        RotorModel(
            pos_frd_m=(
                r.pos_frd_m[0] * error.arm_scale,
                r.pos_frd_m[1] * error.arm_scale,
                r.pos_frd_m[2],
            ),
            yaw_torque_sign=r.yaw_torque_sign,
            torque_per_thrust_m=r.torque_per_thrust_m,
            min_thrust_n=r.min_thrust_n,
            max_thrust_n=r.max_thrust_n,
            time_constant_s=r.time_constant_s,
            time_constant_down_s=r.time_constant_down_s,
        )
        for r in profile.rotors
    )
    return VehicleModel(
        mass_kg=profile.mass_kg * error.mass_scale,
        inertia_kg_m2=tuple(tuple(v * s for v in row) for row in j),  # type: ignore[arg-type]
        gravity_m_s2=profile.gravity_m_s2,
        rotors=rotors,
        max_tilt_rad=profile.max_tilt_rad,
        linear_drag_frd_n_s_m=profile.drag.linear_frd_n_s_m,
    )
