"""A small rigid-body quadrotor for closed-loop controller tests (independent of firmware_sim).

Plain-float semi-implicit Euler at 1 kHz: rotor first-order lag (exact), thrust along body −z,
full inertia with gyroscopic term, no drag, no ground. Its truth is handed to the controller
as a perfect estimate.
"""

from __future__ import annotations

import math

import numpy as np

from firmware_sim.rotations import quat_mul, quat_normalize, quat_rotate
from quadsitl.control.model import RotorModel, VehicleModel
from quadsitl.estimation.estimate import StateEstimate


def iris_like(tau_s: float = 0.0125, max_thrust_n: float = 7.0664) -> VehicleModel:
    """m = 1.5 kg, I = diag(0.029, 0.029, 0.055), arm 0.25 m, X layout (the brief's stand-in)."""
    d = 0.25 / math.sqrt(2.0)
    rotors = tuple(
        RotorModel(pos_frd_m=(x, y, 0.0), yaw_torque_sign=s, torque_per_thrust_m=0.06,
                   min_thrust_n=0.0, max_thrust_n=max_thrust_n, time_constant_s=tau_s)
        for x, y, s in ((d, d, 1), (-d, -d, 1), (d, -d, -1), (-d, d, -1))
    )
    return VehicleModel(mass_kg=1.5, inertia_kg_m2=((0.029, 0.0, 0.0), (0.0, 0.029, 0.0), (0.0, 0.0, 0.055)),
                        gravity_m_s2=9.81, rotors=rotors, max_tilt_rad=math.radians(35.0))


class Plant:
    def __init__(self, model: VehicleModel, *, pos=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0),
                 mass_scale: float = 1.0, thrust_scale: float = 1.0, hover: bool = True) -> None:
        self.model = model
        self.m = model.mass_kg * mass_scale
        self.g = model.gravity_m_s2
        self.J = model.inertia_kg_m2
        self.J_inv = [[float(v) for v in row] for row in np.linalg.inv(np.array(self.J))]
        self.pos = list(pos)
        self.vel = [0.0, 0.0, 0.0]
        self.q = q
        self.w = [0.0, 0.0, 0.0]
        n = len(model.rotors)
        self.thrust = [self.m * self.g / n if hover else 0.0] * n
        self.thrust_scale = thrust_scale
        self.disturbance_force_ned = (0.0, 0.0, 0.0)

    def step(self, cmd: tuple[float, ...], dt: float) -> None:
        rotors = self.model.rotors
        f = tx = ty = tz = 0.0
        for i, r in enumerate(rotors):
            c = min(max(cmd[i], r.min_thrust_n), r.max_thrust_n)
            self.thrust[i] += (c - self.thrust[i]) * (1.0 - math.exp(-dt / r.time_constant_s))
            t = self.thrust[i] * self.thrust_scale
            f += t
            tx += -r.pos_frd_m[1] * t
            ty += r.pos_frd_m[0] * t
            tz += r.yaw_torque_sign * r.torque_per_thrust_m * t
        fn = quat_rotate(self.q, (0.0, 0.0, -f))
        d = self.disturbance_force_ned
        acc = [(fn[i] + d[i]) / self.m for i in range(3)]
        acc[2] += self.g
        self.acc = acc
        for i in range(3):
            self.vel[i] += acc[i] * dt
            self.pos[i] += self.vel[i] * dt
        J, w = self.J, self.w
        h = [sum(J[i][k] * w[k] for k in range(3)) for i in range(3)]
        rhs = (tx - (w[1] * h[2] - w[2] * h[1]), ty - (w[2] * h[0] - w[0] * h[2]), tz - (w[0] * h[1] - w[1] * h[0]))
        Ji = self.J_inv
        for i in range(3):
            w[i] += (Ji[i][0] * rhs[0] + Ji[i][1] * rhs[1] + Ji[i][2] * rhs[2]) * dt
        half = 0.5 * dt
        self.q = quat_normalize(quat_mul(self.q, (1.0, half * w[0], half * w[1], half * w[2])))

    def estimate(self, t_us: int) -> StateEstimate:
        w, x, y, z = self.q
        yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
        pos = tuple(self.pos)
        return StateEstimate(t_us=t_us, pos_ned_m=pos, vel_ned_m_s=tuple(self.vel), q_ned_frd=self.q,
                             rate_frd_rad_s=tuple(self.w), yaw_rad=yaw, pos_meas_ned_m=pos,
                             pos_meas_t_us=t_us, heading_meas_rad=yaw, attitude_valid=True,
                             position_valid=True)
