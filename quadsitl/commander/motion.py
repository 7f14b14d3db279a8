"""Smooth references for the commander's own moves: go-to, hold, descend, and chains of them.

Every move is a ``mission.flat_reference.Trajectory`` in NED metres relative to home, sampled as a
``FlatReference`` with derivatives to snap, so GPI and the baseline can fly it directly.

A go-to is a rest-to-rest straight line with the 9th-order "smootherstep" profile
``s(τ) = 126τ⁵ − 420τ⁶ + 540τ⁷ − 315τ⁸ + 70τ⁹`` (zero velocity, acceleration, jerk and snap
at both ends: C⁴ joins, what a differentially flat controller needs). Its duration is the
shortest that keeps peak speed and acceleration within the given limits:
``max|s'| = 630/256`` and ``max|s''| ≈ 7.51`` (computed below).

A descent starts from rest, ramps its velocity with the same profile and then sinks at a
constant rate for ever; the commander stops it when the vehicle is on the ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mission.flat_reference import FlatReference, Vec3, flat_reference
from mission.primitives import (
    SMOOTHSTEP9_DERIVS as _SD,
    SMOOTHSTEP9_INTEGRAL_POLY as _S_INT,
    SMOOTHSTEP9_PEAK_ACC as S_ACC_PEAK,
    SMOOTHSTEP9_PEAK_RATE as S_VEL_PEAK,
    poly_eval as _poly,
    wrap_pi,
)


@dataclass(frozen=True, slots=True, kw_only=True)
class Limits:
    """Speed/acceleration limits of one move (m/s, m/s², rad/s)."""

    speed_h_m_s: float
    speed_up_m_s: float
    speed_down_m_s: float
    acc_h_m_s2: float
    acc_v_m_s2: float
    yaw_rate_rad_s: float


class Hold:
    """Stay at one point and heading for ever."""

    duration_s = math.inf

    def __init__(self, pos_ned_m: Vec3, yaw_rad: float) -> None:
        self.end_pos_ned_m = pos_ned_m
        self.end_yaw_rad = yaw_rad
        self._ref = FlatReference(pos_ned_m=pos_ned_m, yaw_rad=yaw_rad)

    def sample(self, t_s: float) -> FlatReference:
        return self._ref


class Move:
    """Rest-to-rest straight line from ``p0`` to ``p1`` turning from ``yaw0`` to ``yaw1``."""

    def __init__(self, p0: Vec3, p1: Vec3, yaw0: float, yaw1: float, lim: Limits) -> None:
        self.p0 = p0
        self.end_pos_ned_m = p1
        self.d = (p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2])
        self.yaw0 = yaw0
        self.dyaw = wrap_pi(yaw1 - yaw0)
        self.end_yaw_rad = yaw0 + self.dyaw
        h = math.hypot(self.d[0], self.d[1])
        v = self.d[2]
        v_speed = lim.speed_down_m_s if v > 0 else lim.speed_up_m_s
        self.duration_s = max(
            0.5,
            S_VEL_PEAK * h / lim.speed_h_m_s,
            math.sqrt(S_ACC_PEAK * h / lim.acc_h_m_s2),
            S_VEL_PEAK * abs(v) / v_speed,
            math.sqrt(S_ACC_PEAK * abs(v) / lim.acc_v_m_s2),
            S_VEL_PEAK * abs(self.dyaw) / lim.yaw_rate_rad_s,
        )
        T = self.duration_s
        self._k = (1.0, 1.0 / T, 1.0 / (T * T), 1.0 / T**3, 1.0 / T**4)  # d^i/dt^i = k_i d^i/dτ^i
        # At rest before and after the move: one reference each, built once (the commander
        # samples a finished move at the control rate for as long as it hovers there).
        self._start = FlatReference(pos_ned_m=p0, yaw_rad=wrap_pi(yaw0))
        self._end = FlatReference(pos_ned_m=(p0[0] + self.d[0], p0[1] + self.d[1], p0[2] + self.d[2]),
                                  yaw_rad=wrap_pi(self.end_yaw_rad))

    def sample(self, t_s: float) -> FlatReference:
        T = self.duration_s
        if t_s >= T:
            return self._end
        if t_s <= 0.0:
            return self._start
        tau = t_s / T
        s = [_poly(c, tau) for c in _SD]
        d = self.d
        p0 = self.p0
        k = self._k
        der = [(d[0] * s[i] * k[i], d[1] * s[i] * k[i], d[2] * s[i] * k[i]) for i in range(5)]
        return flat_reference((p0[0] + der[0][0], p0[1] + der[0][1], p0[2] + der[0][2]),
                              der[1], der[2], der[3], der[4], wrap_pi(self.yaw0 + self.dyaw * s[0]),
                              self.dyaw * s[1] * k[1], self.dyaw * s[2] * k[2])


class Descend:
    """From rest at ``p0``, ramp to ``speed`` down over ``ramp_s``, then sink steadily."""

    duration_s = math.inf

    def __init__(self, p0: Vec3, yaw_rad: float, speed_m_s: float, acc_m_s2: float) -> None:
        self.p0 = p0
        self.end_pos_ned_m = p0
        self.end_yaw_rad = yaw_rad
        self.v = speed_m_s
        self.ramp_s = max(0.2, S_VEL_PEAK * speed_m_s / acc_m_s2)

    def sample(self, t_s: float) -> FlatReference:
        T, v = self.ramp_s, self.v
        t = max(t_s, 0.0)
        if t < T:
            tau = t / T
            dz = v * T * _poly(_S_INT, tau)
            vz = v * _poly(_SD[0], tau)
            az = v * _poly(_SD[1], tau) / T
            jz = v * _poly(_SD[2], tau) / (T * T)
            sz = v * _poly(_SD[3], tau) / T**3
        else:
            dz = v * T * 0.5 + v * (t - T)
            vz, az, jz, sz = v, 0.0, 0.0, 0.0
        x, y, z = self.p0
        return flat_reference((x, y, z + dz), (0.0, 0.0, vz), (0.0, 0.0, az), (0.0, 0.0, jz),
                              (0.0, 0.0, sz), self.end_yaw_rad, 0.0, 0.0)


class Brake:
    """From ``p0`` moving at ``v0``, slow smoothly to rest: ``v(t) = v0·(1 − s(t/T))``.

    Acceleration starts and ends at zero; the peak deceleration is ``|v0|·max s′/T``, so
    ``T = S_VEL_PEAK·|v0|/a_max``; the vehicle comes to rest ``v0·T/2`` further on.
    """

    def __init__(self, p0: Vec3, v0: Vec3, yaw_rad: float, acc_m_s2: float) -> None:
        self.p0, self.v0 = p0, v0
        speed = math.sqrt(v0[0] ** 2 + v0[1] ** 2 + v0[2] ** 2)
        self.duration_s = max(0.2, S_VEL_PEAK * speed / acc_m_s2)
        T = self.duration_s
        self.end_pos_ned_m = (p0[0] + v0[0] * T / 2, p0[1] + v0[1] * T / 2, p0[2] + v0[2] * T / 2)
        self.end_yaw_rad = yaw_rad

    def sample(self, t_s: float) -> FlatReference:
        T = self.duration_s
        tau = min(max(t_s / T, 0.0), 1.0)
        # position p0 + v0·T·(τ − ∫s), velocity v0·(1 − s), and −v0·s⁽ᵏ⁾/T^k above
        g = (T * (tau - _poly(_S_INT, tau)), 1.0 - _poly(_SD[0], tau), -_poly(_SD[1], tau) / T,
             -_poly(_SD[2], tau) / T**2, -_poly(_SD[3], tau) / T**3)
        if tau >= 1.0:
            g = (T * 0.5, 0.0, 0.0, 0.0, 0.0)
        p0, v0 = self.p0, self.v0
        d = [(v0[0] * k, v0[1] * k, v0[2] * k) for k in g]
        return flat_reference((p0[0] + d[0][0], p0[1] + d[0][1], p0[2] + d[0][2]),
                              d[1], d[2], d[3], d[4], self.end_yaw_rad, 0.0, 0.0)
