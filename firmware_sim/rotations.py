"""Quaternion and rotation helpers on plain floats — the one copy shared by sim and stack.

Conventions (see DESIGN.md):
- Quaternions are scalar-first ``(w, x, y, z)``, as MAVLink sends them.
- ``q_ned_frd`` rotates body-FRD vectors into the world NED frame:
  ``rotate(q_ned_frd, v_frd) == v_ned``.
- Euler angles are the aerospace ZYX sequence (yaw ψ, then pitch θ, then roll φ).

Everything works on tuples of Python floats: these run inside the 1 kHz tick, where small
numpy arrays cost 15–30× more than scalar arithmetic. ``to_scipy``/``from_scipy`` are the only
place the scalar-last scipy convention is touched.
"""

from __future__ import annotations

import math

Vec3 = tuple[float, float, float]
Quat = tuple[float, float, float, float]
Mat3 = tuple[Vec3, Vec3, Vec3]

IDENTITY_QUAT: Quat = (1.0, 0.0, 0.0, 0.0)


def quat_mul(a: Quat, b: Quat) -> Quat:
    """Hamilton product ``a ⊗ b`` (apply ``b`` first, then ``a``)."""
    aw, ax, ay, az = a
    bw, bx, by, bz = b
    return (
        aw * bw - ax * bx - ay * by - az * bz,
        aw * bx + ax * bw + ay * bz - az * by,
        aw * by - ax * bz + ay * bw + az * bx,
        aw * bz + ax * by - ay * bx + az * bw,
    )


def quat_conj(q: Quat) -> Quat:
    return (q[0], -q[1], -q[2], -q[3])


def quat_normalize(q: Quat) -> Quat:
    w, x, y, z = q
    n = math.sqrt(w * w + x * x + y * y + z * z)
    if n == 0.0:
        return IDENTITY_QUAT
    inv = 1.0 / n
    return (w * inv, x * inv, y * inv, z * inv)


def quat_rotate(q: Quat, v: Vec3) -> Vec3:
    """Rotate ``v`` by unit quaternion ``q`` (``q ⊗ v ⊗ q*``), without building a matrix."""
    w, x, y, z = q
    vx, vy, vz = v
    # t = 2 q_vec × v ; v' = v + w t + q_vec × t
    tx = 2.0 * (y * vz - z * vy)
    ty = 2.0 * (z * vx - x * vz)
    tz = 2.0 * (x * vy - y * vx)
    return (
        vx + w * tx + (y * tz - z * ty),
        vy + w * ty + (z * tx - x * tz),
        vz + w * tz + (x * ty - y * tx),
    )


def quat_rotate_inv(q: Quat, v: Vec3) -> Vec3:
    """Rotate ``v`` by the inverse of unit quaternion ``q`` (world → body for ``q_ned_frd``)."""
    return quat_rotate((q[0], -q[1], -q[2], -q[3]), v)


def quat_to_dcm(q: Quat) -> Mat3:
    """Rotation matrix ``R_ned_frd`` (rows) from ``q_ned_frd``."""
    w, x, y, z = q
    xx, yy, zz = x * x, y * y, z * z
    xy, xz, yz = x * y, x * z, y * z
    wx, wy, wz = w * x, w * y, w * z
    return (
        (1.0 - 2.0 * (yy + zz), 2.0 * (xy - wz), 2.0 * (xz + wy)),
        (2.0 * (xy + wz), 1.0 - 2.0 * (xx + zz), 2.0 * (yz - wx)),
        (2.0 * (xz - wy), 2.0 * (yz + wx), 1.0 - 2.0 * (xx + yy)),
    )


def quat_from_euler(roll_rad: float, pitch_rad: float, yaw_rad: float) -> Quat:
    """``q_ned_frd`` from ZYX Euler angles."""
    cr, sr = math.cos(0.5 * roll_rad), math.sin(0.5 * roll_rad)
    cp, sp = math.cos(0.5 * pitch_rad), math.sin(0.5 * pitch_rad)
    cy, sy = math.cos(0.5 * yaw_rad), math.sin(0.5 * yaw_rad)
    return (
        cr * cp * cy + sr * sp * sy,
        sr * cp * cy - cr * sp * sy,
        cr * sp * cy + sr * cp * sy,
        cr * cp * sy - sr * sp * cy,
    )


def quat_to_euler(q: Quat) -> Vec3:
    """ZYX Euler angles ``(roll, pitch, yaw)`` in radians from ``q_ned_frd``."""
    w, x, y, z = q
    roll = math.atan2(2.0 * (w * x + y * z), 1.0 - 2.0 * (x * x + y * y))
    s = 2.0 * (w * y - z * x)
    pitch = math.asin(1.0 if s > 1.0 else -1.0 if s < -1.0 else s)
    yaw = math.atan2(2.0 * (w * z + x * y), 1.0 - 2.0 * (y * y + z * z))
    return (roll, pitch, yaw)


def quat_from_axis_angle(axis: Vec3, angle_rad: float) -> Quat:
    ax, ay, az = axis
    n = math.sqrt(ax * ax + ay * ay + az * az)
    if n == 0.0:
        return IDENTITY_QUAT
    s = math.sin(0.5 * angle_rad) / n
    return (math.cos(0.5 * angle_rad), ax * s, ay * s, az * s)


def quat_from_rotvec(rv: Vec3) -> Quat:
    """Quaternion of a rotation vector (axis × angle), exact for any angle."""
    ax, ay, az = rv
    angle = math.sqrt(ax * ax + ay * ay + az * az)
    if angle < 1e-12:
        return quat_normalize((1.0, 0.5 * ax, 0.5 * ay, 0.5 * az))
    s = math.sin(0.5 * angle) / angle
    return (math.cos(0.5 * angle), ax * s, ay * s, az * s)


def tilt_rad(q: Quat) -> float:
    """Angle between body down (FRD z) and world down (NED z)."""
    _, x, y, _ = q
    c = 1.0 - 2.0 * (x * x + y * y)  # R[2][2]
    return math.acos(1.0 if c > 1.0 else -1.0 if c < -1.0 else c)


def wrap_pi(a: float) -> float:
    """Wrap an angle to [-π, π)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi


def to_scipy(q: Quat):
    """scipy ``Rotation`` from a scalar-first quaternion (the one place the order flips)."""
    from scipy.spatial.transform import Rotation

    return Rotation.from_quat([q[1], q[2], q[3], q[0]])


def from_scipy(rot) -> Quat:
    x, y, z, w = (float(c) for c in rot.as_quat())
    return (w, x, y, z)
