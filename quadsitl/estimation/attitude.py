"""Attitude from the IMU: a Mahony complementary filter with gyro-bias estimation.

Frames and units: ``q_ned_frd`` scalar-first (rotates FRD vectors into NED), body rates in
rad/s FRD, specific force in m/s² FRD.

Mahony, Hamel & Pflimlin, "Nonlinear complementary filters on the special orthogonal group"
(IEEE TAC 2008), explicit form: with a measured direction ``v`` and its prediction ``v̂`` from
the current estimate (both in the body frame),

    e = v × v̂ ,   ω = ω_gyro − b̂ + k_P e ,   ḃ = −k_I e ,   q̇ = ½ q ⊗ (0, ω).

The accelerometer measures the specific force ``f = R^T (a − g)``; it is compared with the
specific force expected from the kinematic acceleration ``a`` (zero, or the position
filter's estimate); the correction is weighted down as ``|f|`` departs from the expected
magnitude (an acceleration the estimate does not know about). Heading comes from the magnetometer's
``heading_rad`` as a rotation about world down (so it never disturbs the tilt), applied by
:meth:`correct_heading` at the magnetometer's rate.

Plain floats throughout: :meth:`update` runs once per IMU sample (1 kHz).
"""

from __future__ import annotations

import math


class MahonyFilter:
    __slots__ = ("w", "x", "y", "z", "bx", "by", "bz", "bias_max", "g", "acc_gate")

    def __init__(self, *, gravity_m_s2: float, acc_gate_m_s2: float, bias_max_rad_s: float) -> None:
        self.w, self.x, self.y, self.z = 1.0, 0.0, 0.0, 0.0
        self.bx = self.by = self.bz = 0.0
        self.bias_max = bias_max_rad_s
        self.g = gravity_m_s2
        self.acc_gate = acc_gate_m_s2

    # ------------------------------------------------------------------ initialisation
    def align(self, accel_frd_m_s2: tuple[float, float, float], yaw_rad: float) -> None:
        """Level from one accelerometer reading (roll, pitch), heading from ``yaw_rad``."""
        ax, ay, az = accel_frd_m_s2
        fn = math.sqrt(ax * ax + ay * ay + az * az)
        if abs(fn - self.g) > 0.3 * self.g:
            # Not at rest (free fall, a jolt): the reading says nothing about tilt; start level.
            ax, ay, az = 0.0, 0.0, -self.g
        # At rest f = R^T (0, 0, −g): roll = atan2(−f_y, −f_z), pitch = atan2(f_x, √(f_y²+f_z²)).
        roll = math.atan2(-ay, -az) if (ay != 0.0 or az != 0.0) else 0.0
        pitch = math.atan2(ax, math.sqrt(ay * ay + az * az))
        cr, sr = math.cos(0.5 * roll), math.sin(0.5 * roll)
        cp, sp = math.cos(0.5 * pitch), math.sin(0.5 * pitch)
        cy, sy = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
        self.w = cr * cp * cy + sr * sp * sy
        self.x = sr * cp * cy - cr * sp * sy
        self.y = cr * sp * cy + sr * cp * sy
        self.z = cr * cp * sy - sr * sp * cy

    # ------------------------------------------------------------------ per IMU sample
    def update(
        self,
        gx: float, gy: float, gz: float,
        ax: float, ay: float, az: float,
        rn: float, re: float, rd: float,
        dt_s: float, kp: float, ki: float,
    ) -> tuple[float, float, float]:
        """Integrate one gyro/accelerometer sample; return the bias-corrected body rate.

        ``(rn, re, rd)`` is the specific force expected in NED: ``a_kin − g`` with ``a_kin`` the
        kinematic acceleration (0 in hover, or an estimate from the position filter, as in
        PX4's attitude_estimator_q), so sustained accelerations do not tilt the estimate.
        """
        w, x, y, z = self.w, self.x, self.y, self.z
        ex = ey = ez = 0.0
        fn = math.sqrt(ax * ax + ay * ay + az * az)
        refn = math.sqrt(rn * rn + re * re + rd * rd)
        if fn > 1e-3 and refn > 1e-3:
            dev = abs(fn - refn)
            gate = self.acc_gate
            if dev < gate:
                weight = (1.0 - dev / gate) / (fn * refn)
                # predicted specific force in body: R^T r (rotate by q*)
                tx = 2.0 * (-y * rd + z * re)
                ty = 2.0 * (-z * rn + x * rd)
                tz = 2.0 * (-x * re + y * rn)
                ux = rn + w * tx + (-y * tz + z * ty)
                uy = re + w * ty + (-z * tx + x * tz)
                uz = rd + w * tz + (-x * ty + y * tx)
                ex = (ay * uz - az * uy) * weight
                ey = (az * ux - ax * uz) * weight
                ez = (ax * uy - ay * ux) * weight
        if ki > 0.0:
            self._integrate_bias(ex, ey, ez, ki * dt_s)
        rx = gx - self.bx
        ry = gy - self.by
        rz = gz - self.bz
        ox = rx + kp * ex
        oy = ry + kp * ey
        oz = rz + kp * ez
        h = 0.5 * dt_s
        # q ⊗ (0, ω) · dt/2, first order, then renormalise (error ~θ³/12 per step, θ = |ω| dt:
        # 5e-9 rad at 1 rad/s over the 4 ms the estimator propagates)
        nw = w + h * (-x * ox - y * oy - z * oz)
        nx = x + h * (w * ox + y * oz - z * oy)
        ny = y + h * (w * oy - x * oz + z * ox)
        nz = z + h * (w * oz + x * oy - y * ox)
        inv = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
        self.w, self.x, self.y, self.z = nw * inv, nx * inv, ny * inv, nz * inv
        return rx, ry, rz

    def _integrate_bias(self, ex: float, ey: float, ez: float, k: float) -> None:
        lim = self.bias_max
        bx = self.bx - k * ex
        by = self.by - k * ey
        bz = self.bz - k * ez
        self.bx = lim if bx > lim else -lim if bx < -lim else bx
        self.by = lim if by > lim else -lim if by < -lim else by
        self.bz = lim if bz > lim else -lim if bz < -lim else bz

    # ------------------------------------------------------------------ heading
    def yaw(self) -> float:
        w, x, y, z = self.w, self.x, self.y, self.z
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))

    def correct_heading(self, yaw_err_rad: float, fraction: float, ki_dt: float) -> float:
        """Rotate about world down by ``fraction`` of the heading error; feed the bias.

        Returns the yaw actually applied (for the estimator's latency bookkeeping).
        """
        w, x, y, z = self.w, self.x, self.y, self.z
        if ki_dt > 0.0:
            # The world-down error seen in the body: R^T (0, 0, e) = e · (row 3 of R).
            e = yaw_err_rad
            self._integrate_bias(
                2.0 * (x * z - w * y) * e, 2.0 * (y * z + w * x) * e, (1.0 - 2.0 * (x * x + y * y)) * e, ki_dt
            )
        a = 0.5 * fraction * yaw_err_rad
        c, s = math.cos(a), math.sin(a)
        # (c, 0, 0, s) ⊗ q : a rotation about NED z applied on the world side
        self.w = c * w - s * z
        self.x = c * x - s * y
        self.y = c * y + s * x
        self.z = c * z + s * w
        return fraction * yaw_err_rad
