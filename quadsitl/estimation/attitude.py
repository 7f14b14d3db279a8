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
:func:`correct_heading` at the magnetometer's rate.

The update itself, once per IMU batch, is written out (with the estimator's propagation it
belongs to) in ``propagation.propagate``, the compiled kernel's reference; this class holds
the alignment and the state, in entries of the estimator's state
vector (``propagation.W`` … ``BZ``).
"""

from __future__ import annotations

import math

from quadsitl.estimation.propagation import BIAS_MAX, BX, BY, BZ, N_STATE, W, X, Y, Z, feed_bias, vector_field


def correct_heading(s, c, yaw_err_rad: float, fraction: float, ki_dt: float) -> float:
    """Rotate the attitude in ``s`` about world down by ``fraction`` of the heading error; feed
    the gyro bias (``ki_dt``). Returns the yaw applied (for the latency bookkeeping)."""
    w, x, y, z = s[W], s[X], s[Y], s[Z]
    if ki_dt > 0.0:
        # The world-down error seen in the body: R^T (0, 0, e) = e · (row 3 of R); ḃ = −k_I e.
        e = yaw_err_rad
        ex, ey, ez = 2.0 * (x * z - w * y) * e, 2.0 * (y * z + w * x) * e, (1.0 - 2.0 * (x * x + y * y)) * e
        feed_bias(s, ki_dt, ex, ey, ez, c[BIAS_MAX])
    a = 0.5 * fraction * yaw_err_rad
    ca, sa = math.cos(a), math.sin(a)
    # (c, 0, 0, s) ⊗ q : a rotation about NED z applied on the world side
    s[W] = ca * w - sa * z
    s[X] = ca * x - sa * y
    s[Y] = ca * y + sa * x
    s[Z] = ca * z + sa * w
    return fraction * yaw_err_rad


class MahonyFilter:
    __slots__ = ("_s", "g")
    w, x, y, z = vector_field(W), vector_field(X), vector_field(Y), vector_field(Z)
    bx, by, bz = vector_field(BX), vector_field(BY), vector_field(BZ)

    def __init__(self, state=None, *, gravity_m_s2: float) -> None:
        """``state``: the estimator's state vector (this filter's own when None)."""
        self._s = [0.0] * N_STATE if state is None else state
        self.w, self.x, self.y, self.z = 1.0, 0.0, 0.0, 0.0
        self.bx = self.by = self.bz = 0.0
        self.g = gravity_m_s2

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

    # ------------------------------------------------------------------ heading
    def yaw(self) -> float:
        w, x, y, z = self.w, self.x, self.y, self.z
        return math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
