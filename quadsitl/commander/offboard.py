"""Offboard setpoints (SET_POSITION_TARGET_LOCAL_NED, by type mask) smoothed into a reference.

A setpoint may give any of position, velocity, acceleration (NED, metres, relative to home),
yaw and yaw rate; ``None`` means "not given". The filter is a critically damped second-order
tracker with natural frequency ``ω = 1/τ`` (``MPC_OFF_TAU``):

    a = a_sp + 2ω (v_sp − v) + ω² (p_sp − p)     (position given)
    a = a_sp + 2ω (v_sp − v)                      (velocity only: the position integrates)

with speed and acceleration clipped to the auto-move limits, integrated semi-implicitly at
the control rate. Jerk and snap are the finite differences of the acceleration (zero is also
acceptable to the controllers; these keep GPI's feed-forward consistent).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mission.flat_reference import FlatReference, Vec3


@dataclass(frozen=True, slots=True, kw_only=True)
class OffboardTarget:
    pos_ned_m: Vec3 | None = None
    vel_ned_m_s: Vec3 | None = None
    acc_ned_m_s2: Vec3 | None = None
    yaw_rad: float | None = None
    yaw_rate_rad_s: float | None = None


def _clip_norm(v: list[float], limit: float) -> None:
    n = math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])
    if n > limit:
        k = limit / n
        v[0] *= k
        v[1] *= k
        v[2] *= k


class OffboardFilter:
    def __init__(self, pos_ned_m: Vec3, yaw_rad: float, tau_s: float, v_max: float, a_max: float) -> None:
        self.p = list(pos_ned_m)
        self.v = [0.0, 0.0, 0.0]
        self.a = [0.0, 0.0, 0.0]
        self.j = [0.0, 0.0, 0.0]
        self.yaw = yaw_rad
        self.yaw_rate = 0.0
        self.tau_s = tau_s
        self.v_max = v_max
        self.a_max = a_max
        self.target = OffboardTarget(pos_ned_m=pos_ned_m, yaw_rad=yaw_rad)
        self._t_us: int | None = None

    def step(self, t_us: int) -> FlatReference:
        dt = 0.0 if self._t_us is None else (t_us - self._t_us) * 1e-6
        self._t_us = t_us
        if dt > 0.0:
            self._integrate(min(dt, 0.05))
        return FlatReference(
            pos_ned_m=(self.p[0], self.p[1], self.p[2]),
            vel_ned_m_s=(self.v[0], self.v[1], self.v[2]),
            acc_ned_m_s2=(self.a[0], self.a[1], self.a[2]),
            jerk_ned_m_s3=(self.j[0], self.j[1], self.j[2]),
            yaw_rad=self.yaw,
            yaw_rate_rad_s=self.yaw_rate,
        )

    def _integrate(self, dt: float) -> None:
        w = 1.0 / self.tau_s
        tg = self.target
        a_ff = tg.acc_ned_m_s2 or (0.0, 0.0, 0.0)
        v_sp = tg.vel_ned_m_s or (0.0, 0.0, 0.0)
        a = [a_ff[i] + 2.0 * w * (v_sp[i] - self.v[i]) for i in range(3)]
        if tg.pos_ned_m is not None:
            for i in range(3):
                a[i] += w * w * (tg.pos_ned_m[i] - self.p[i])
        _clip_norm(a, self.a_max)
        for i in range(3):
            self.j[i] = (a[i] - self.a[i]) / dt
            self.a[i] = a[i]
            self.v[i] += a[i] * dt
        _clip_norm(self.v, self.v_max)
        for i in range(3):
            self.p[i] += self.v[i] * dt
        if tg.yaw_rad is not None:
            err = (tg.yaw_rad - self.yaw + math.pi) % (2.0 * math.pi) - math.pi
            self.yaw_rate = err * w
        elif tg.yaw_rate_rad_s is not None:
            self.yaw_rate = tg.yaw_rate_rad_s
        else:
            self.yaw_rate = 0.0
        self.yaw = (self.yaw + self.yaw_rate * dt + math.pi) % (2.0 * math.pi) - math.pi
