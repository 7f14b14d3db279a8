"""The 13-state rigid body of the quadrotor, integrated by RK4 in plain Python floats.

State ``(pn, pe, pd, vn, ve, vd, qw, qx, qy, qz, wx, wy, wz)``: position and velocity in
world NED (m, m/s), attitude ``q_ned_frd`` (scalar first), body rates FRD (rad/s).

Equations (Newton–Euler, body forces held constant over a step):

- ``ṗ = v``
- ``m v̇ = R(q) (F_drag + (0, 0, −T)) + m (0, 0, g)``, with the body drag on the air-relative
  velocity ``u = R(q)ᵀ (v − wind)``: ``F_drag,i = −(c_lin,i + c_quad,i |u_i|) u_i`` — wind acts
  only through drag.
- ``q̇ = ½ q ⊗ (0, ω)``
- ``J ω̇ = τ − ω × J ω − c_ang ∘ ω`` with the full inertia tensor ``J``.

RK4 at a fixed step; the quaternion is renormalised after each step. The kernel works on
scalars bound in a closure: one RK4 step is four derivative evaluations of ~120 flops, which
in plain floats costs a few µs (numpy on 3-vectors costs 10–20× more, see STYLE.md). The
readable numpy form lives in ``tests/firmware_sim/test_rigid_body.py`` as the reference the
kernel is checked against.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from firmware_sim.rotations import Mat3, Vec3

State = tuple[float, ...]  # 13 floats, order as in the module docstring

# (state, thrust_n, tx, ty, tz, wind_n, wind_e, wind_d, dt_s) -> state
StepFn = Callable[[State, float, float, float, float, float, float, float, float], State]


def make_state(pos_ned_m: Vec3 = (0.0, 0.0, 0.0), vel_ned_m_s: Vec3 = (0.0, 0.0, 0.0),
               q_ned_frd: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
               rate_frd_rad_s: Vec3 = (0.0, 0.0, 0.0)) -> State:
    return tuple(float(x) for x in (*pos_ned_m, *vel_ned_m_s, *q_ned_frd, *rate_frd_rad_s))


def make_rk4(mass_kg: float, inertia_kg_m2: Mat3, gravity_m_s2: float,
             drag_linear_frd: Vec3 = (0.0, 0.0, 0.0), drag_quadratic_frd: Vec3 = (0.0, 0.0, 0.0),
             drag_angular_frd: Vec3 = (0.0, 0.0, 0.0)) -> tuple[StepFn, Callable]:
    """Build the RK4 step and the body specific-force function for one airframe.

    Returns ``(rk4_step, specific_force)``; ``specific_force(state, thrust_n, wind_ned)`` is
    what an ideal accelerometer reads in free flight, ``(F_drag + (0, 0, −T)) / m`` in FRD.
    """
    inv_m = 1.0 / mass_kg
    g = float(gravity_m_s2)
    (j00, j01, j02), (j10, j11, j12), (j20, j21, j22) = (tuple(map(float, r)) for r in inertia_kg_m2)
    ji = np.linalg.inv(np.array(inertia_kg_m2, dtype=float))
    (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = (tuple(float(x) for x in r) for r in ji)
    cl0, cl1, cl2 = (float(c) for c in drag_linear_frd)
    cq0, cq1, cq2 = (float(c) for c in drag_quadratic_frd)
    ca0, ca1, ca2 = (float(c) for c in drag_angular_frd)

    def deriv(vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, thrust, tx, ty, tz, wn, we, wd):
        # rotation matrix R_ned_frd from q (entries named rRC)
        xx, yy, zz = qx * qx, qy * qy, qz * qz
        xy, xz, yz = qx * qy, qx * qz, qy * qz
        wxq, wyq, wzq = qw * qx, qw * qy, qw * qz
        r00 = 1.0 - 2.0 * (yy + zz)
        r01 = 2.0 * (xy - wzq)
        r02 = 2.0 * (xz + wyq)
        r10 = 2.0 * (xy + wzq)
        r11 = 1.0 - 2.0 * (xx + zz)
        r12 = 2.0 * (yz - wxq)
        r20 = 2.0 * (xz - wyq)
        r21 = 2.0 * (yz + wxq)
        r22 = 1.0 - 2.0 * (xx + yy)
        # air-relative velocity in FRD, then drag and thrust in FRD
        ux, uy, uz = vx - wn, vy - we, vz - wd
        bx = r00 * ux + r10 * uy + r20 * uz
        by = r01 * ux + r11 * uy + r21 * uz
        bz = r02 * ux + r12 * uy + r22 * uz
        fx = -(cl0 + cq0 * abs(bx)) * bx
        fy = -(cl1 + cq1 * abs(by)) * by
        fz = -(cl2 + cq2 * abs(bz)) * bz - thrust
        ax = (r00 * fx + r01 * fy + r02 * fz) * inv_m
        ay = (r10 * fx + r11 * fy + r12 * fz) * inv_m
        az = (r20 * fx + r21 * fy + r22 * fz) * inv_m + g
        # Euler's equation with the full tensor
        hx = j00 * wx + j01 * wy + j02 * wz
        hy = j10 * wx + j11 * wy + j12 * wz
        hz = j20 * wx + j21 * wy + j22 * wz
        mx = tx - (wy * hz - wz * hy) - ca0 * wx
        my = ty - (wz * hx - wx * hz) - ca1 * wy
        mz = tz - (wx * hy - wy * hx) - ca2 * wz
        return (
            ax, ay, az,
            0.5 * (-qx * wx - qy * wy - qz * wz),
            0.5 * (qw * wx + qy * wz - qz * wy),
            0.5 * (qw * wy - qx * wz + qz * wx),
            0.5 * (qw * wz + qx * wy - qy * wx),
            i00 * mx + i01 * my + i02 * mz,
            i10 * mx + i11 * my + i12 * mz,
            i20 * mx + i21 * my + i22 * mz,
        )

    def rk4_step(s, thrust, tx, ty, tz, wn, we, wd, dt):
        pn, pe, pd, vn, ve, vd, qw, qx, qy, qz, wx, wy, wz = s
        h = 0.5 * dt
        a1 = deriv(vn, ve, vd, qw, qx, qy, qz, wx, wy, wz, thrust, tx, ty, tz, wn, we, wd)
        vn2, ve2, vd2 = vn + h * a1[0], ve + h * a1[1], vd + h * a1[2]
        a2 = deriv(vn2, ve2, vd2, qw + h * a1[3], qx + h * a1[4], qy + h * a1[5],
                   qz + h * a1[6], wx + h * a1[7], wy + h * a1[8], wz + h * a1[9],
                   thrust, tx, ty, tz, wn, we, wd)
        vn3, ve3, vd3 = vn + h * a2[0], ve + h * a2[1], vd + h * a2[2]
        a3 = deriv(vn3, ve3, vd3, qw + h * a2[3], qx + h * a2[4], qy + h * a2[5],
                   qz + h * a2[6], wx + h * a2[7], wy + h * a2[8], wz + h * a2[9],
                   thrust, tx, ty, tz, wn, we, wd)
        vn4, ve4, vd4 = vn + dt * a3[0], ve + dt * a3[1], vd + dt * a3[2]
        a4 = deriv(vn4, ve4, vd4, qw + dt * a3[3], qx + dt * a3[4], qy + dt * a3[5],
                   qz + dt * a3[6], wx + dt * a3[7], wy + dt * a3[8], wz + dt * a3[9],
                   thrust, tx, ty, tz, wn, we, wd)
        s6 = dt / 6.0
        qw_ = qw + s6 * (a1[3] + 2.0 * (a2[3] + a3[3]) + a4[3])
        qx_ = qx + s6 * (a1[4] + 2.0 * (a2[4] + a3[4]) + a4[4])
        qy_ = qy + s6 * (a1[5] + 2.0 * (a2[5] + a3[5]) + a4[5])
        qz_ = qz + s6 * (a1[6] + 2.0 * (a2[6] + a3[6]) + a4[6])
        inv = 1.0 / math.sqrt(qw_ * qw_ + qx_ * qx_ + qy_ * qy_ + qz_ * qz_)
        return (
            pn + s6 * (vn + 2.0 * (vn2 + vn3) + vn4),
            pe + s6 * (ve + 2.0 * (ve2 + ve3) + ve4),
            pd + s6 * (vd + 2.0 * (vd2 + vd3) + vd4),
            vn + s6 * (a1[0] + 2.0 * (a2[0] + a3[0]) + a4[0]),
            ve + s6 * (a1[1] + 2.0 * (a2[1] + a3[1]) + a4[1]),
            vd + s6 * (a1[2] + 2.0 * (a2[2] + a3[2]) + a4[2]),
            qw_ * inv, qx_ * inv, qy_ * inv, qz_ * inv,
            wx + s6 * (a1[7] + 2.0 * (a2[7] + a3[7]) + a4[7]),
            wy + s6 * (a1[8] + 2.0 * (a2[8] + a3[8]) + a4[8]),
            wz + s6 * (a1[9] + 2.0 * (a2[9] + a3[9]) + a4[9]),
        )

    def specific_force(s, thrust, wind_ned):
        _, _, _, vn, ve, vd, qw, qx, qy, qz, _, _, _ = s
        a = deriv(vn, ve, vd, qw, qx, qy, qz, 0.0, 0.0, 0.0, thrust, 0.0, 0.0, 0.0, *wind_ned)
        # a = R f / m + g ẑ  →  f/m = Rᵀ (a − g ẑ)
        xx, yy, zz = qx * qx, qy * qy, qz * qz
        ax, ay, az = a[0], a[1], a[2] - g
        return (
            (1.0 - 2.0 * (yy + zz)) * ax + 2.0 * (qx * qy + qw * qz) * ay + 2.0 * (qx * qz - qw * qy) * az,
            2.0 * (qx * qy - qw * qz) * ax + (1.0 - 2.0 * (xx + zz)) * ay + 2.0 * (qy * qz + qw * qx) * az,
            2.0 * (qx * qz + qw * qy) * ax + 2.0 * (qy * qz - qw * qx) * ay + (1.0 - 2.0 * (xx + yy)) * az,
        )

    return rk4_step, specific_force
