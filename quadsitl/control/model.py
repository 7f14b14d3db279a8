"""The controller's model of the vehicle — what the flight stack *believes* it flies.

Built by the runtime from the vehicle profile, optionally perturbed (a scenario can put the
model 10 % off in inertia, 1 % off in mass, ... as the papers' robustness tests do), so the
stack never reads the simulator's true parameters.

Rotor yaw torque convention (FRD body frame): a rotor spinning counter-clockwise seen from
above pushes the body clockwise seen from above, which is +z in FRD, so
``torque_z = yaw_torque_sign * torque_per_thrust_m * thrust`` with ``yaw_torque_sign = +1``
for ``spin: ccw`` and −1 for ``spin: cw``.
"""

from __future__ import annotations

from dataclasses import dataclass

from firmware_sim.rotations import Mat3, Vec3


@dataclass(frozen=True, slots=True, kw_only=True)
class RotorModel:
    pos_frd_m: Vec3
    yaw_torque_sign: int  # +1 ccw, −1 cw (see module docstring)
    torque_per_thrust_m: float  # drag torque / thrust, N·m per N
    min_thrust_n: float
    max_thrust_n: float
    time_constant_s: float  # first-order thrust lag spinning up (s)
    time_constant_down_s: float | None = None  # spinning down; None: the same as up

    @property
    def tau_down_s(self) -> float:
        return self.time_constant_s if self.time_constant_down_s is None else self.time_constant_down_s


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleModel:
    mass_kg: float
    inertia_kg_m2: Mat3  # full tensor, body FRD
    gravity_m_s2: float
    rotors: tuple[RotorModel, ...]
    max_tilt_rad: float
    # Linear body drag F = −c ∘ u on the air-relative velocity u (FRD), for feed-forward;
    # zero where the stack is not told (a controller then rejects drag as a disturbance).
    linear_drag_frd_n_s_m: Vec3 = (0.0, 0.0, 0.0)

    @property
    def weight_n(self) -> float:
        return self.mass_kg * self.gravity_m_s2

    @property
    def max_total_thrust_n(self) -> float:
        return sum(r.max_thrust_n for r in self.rotors)
