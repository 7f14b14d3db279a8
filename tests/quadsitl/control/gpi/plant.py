"""A small rigid-body quadrotor for the GPI unit tests and bench (not the project simulator).

NED/FRD, RK4 at the physics period, rotor thrusts through the shared allocation and a
first-order motor lag, optional external force. Numbers are the Iris profile's (SIM's
``firmware_sim/profiles/iris.yaml``) so tests mean the vehicle the scenarios fly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from firmware_sim.rotations import quat_mul, quat_normalize, quat_rotate, quat_to_euler
from quadsitl.control.allocation import Allocator
from quadsitl.control.model import RotorModel, VehicleModel
from quadsitl.estimation.estimate import StateEstimate


def iris_model(mass_scale: float = 1.0, inertia_scale: float = 1.0, tau_s: float = 0.0125) -> VehicleModel:
    pos = ((0.13, 0.22, -0.023), (-0.13, -0.20, -0.023), (0.13, -0.22, -0.023), (-0.13, 0.20, -0.023))
    sign = (1, 1, -1, -1)
    rotors = tuple(
        RotorModel(pos_frd_m=p, yaw_torque_sign=s, torque_per_thrust_m=0.06, min_thrust_n=0.0,
                   max_thrust_n=7.0664, time_constant_s=tau_s)
        for p, s in zip(pos, sign)
    )
    j = 0.029125 * inertia_scale
    return VehicleModel(
        mass_kg=1.5 * mass_scale,
        inertia_kg_m2=((j, 0.0, 0.0), (0.0, j, 0.0), (0.0, 0.0, 0.055225 * inertia_scale)),
        gravity_m_s2=9.80665, rotors=rotors, max_tilt_rad=math.radians(35.0),
    )


@dataclass(slots=True)
class PlantState:
    pos: tuple[float, float, float]
    vel: tuple[float, float, float]
    q: tuple[float, float, float, float]
    w: tuple[float, float, float]


class Plant:
    def __init__(self, model: VehicleModel, dt_s: float = 0.001, motor_tau_s: float = 0.0,
                 pos_ned_m=(0.0, 0.0, 0.0), q=(1.0, 0.0, 0.0, 0.0), ground: bool = False) -> None:
        self.m = model
        self.alloc = Allocator(model)
        self.dt = dt_s
        self.tau = motor_tau_s
        self.s = PlantState(pos=tuple(pos_ned_m), vel=(0.0, 0.0, 0.0), q=q, w=(0.0, 0.0, 0.0))
        self.thrusts = [0.0] * len(model.rotors)
        self.force_ned = (0.0, 0.0, 0.0)
        self.drag_ned_n_s_m = (0.0, 0.0, 0.0)  # linear drag on the velocity, per NED axis
        self.ground = ground

    def _deriv(self, s: PlantState, thrust: float, tq):
        m, g, j = self.m.mass_kg, self.m.gravity_m_s2, self.m.inertia_kg_m2
        f = quat_rotate(s.q, (0.0, 0.0, -thrust))
        f = tuple(fi + ei - di * vi for fi, ei, di, vi in zip(f, self.force_ned, self.drag_ned_n_s_m, s.vel))
        acc = (f[0] / m, f[1] / m, g + f[2] / m)
        p, q, r = s.w
        h = [sum(j[i][k] * s.w[k] for k in range(3)) for i in range(3)]
        rhs = (tq[0] - (q * h[2] - r * h[1]), tq[1] - (r * h[0] - p * h[2]), tq[2] - (p * h[1] - q * h[0]))
        # diagonal inertia in these tests
        wd = tuple(rhs[i] / j[i][i] for i in range(3))
        qd = quat_mul(s.q, (0.0, 0.5 * p, 0.5 * q, 0.5 * r))
        return s.vel, acc, qd, wd

    def _add(self, s: PlantState, d, h: float) -> PlantState:
        return PlantState(
            pos=tuple(a + h * b for a, b in zip(s.pos, d[0])),
            vel=tuple(a + h * b for a, b in zip(s.vel, d[1])),
            q=tuple(a + h * b for a, b in zip(s.q, d[2])),
            w=tuple(a + h * b for a, b in zip(s.w, d[3])),
        )

    def step(self, cmd_thrusts) -> None:
        if self.tau > 0.0:
            a = 1.0 - math.exp(-self.dt / self.tau)
            self.thrusts = [t + a * (c - t) for t, c in zip(self.thrusts, cmd_thrusts)]
        else:
            self.thrusts = list(cmd_thrusts)
        w = self.alloc.wrench_from_thrusts(tuple(self.thrusts))
        thrust, tq = w.thrust_n, w.torque_frd_n_m
        s, h = self.s, self.dt
        k1 = self._deriv(s, thrust, tq)
        k2 = self._deriv(self._add(s, k1, h / 2), thrust, tq)
        k3 = self._deriv(self._add(s, k2, h / 2), thrust, tq)
        k4 = self._deriv(self._add(s, k3, h), thrust, tq)
        d = tuple(tuple((a + 2 * b + 2 * c + e) / 6 for a, b, c, e in zip(*parts)) for parts in zip(k1, k2, k3, k4))
        n = self._add(s, d, h)
        n.q = quat_normalize(n.q)
        if self.ground and n.pos[2] > 0.0:  # flat ground at z = 0: no penetration, no sliding
            n = PlantState(pos=(s.pos[0], s.pos[1], 0.0), vel=(0.0, 0.0, 0.0), q=s.q, w=(0.0, 0.0, 0.0))
        self.s = n

    def estimate(self, t_us: int, fix=None) -> StateEstimate:
        s = self.s
        pos, t_fix = fix if fix is not None else (s.pos, t_us)
        return StateEstimate(
            t_us=t_us, pos_ned_m=s.pos, vel_ned_m_s=s.vel, q_ned_frd=s.q, rate_frd_rad_s=s.w,
            yaw_rad=quat_to_euler(s.q)[2], pos_meas_ned_m=pos, pos_meas_t_us=t_fix,
            heading_meas_rad=quat_to_euler(s.q)[2], attitude_valid=True, position_valid=True,
        )
