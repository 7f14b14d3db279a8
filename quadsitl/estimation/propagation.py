"""The estimator's state vector and its per-tick kernels: the propagation over one IMU batch
and the extrapolation of a published estimate (the corrections are kernels too, beside their
filters: ``position_kf.correct``, ``position_kf.propagate_covariance``,
``attitude.correct_heading``). Readable Python (the reference), compiled by
``quadsitl.kernels`` (``QUADSITL_JIT=0`` flies this code as it stands), tested bit for bit.

The state all of them read and write is one float vector ``x`` (a float64 array when
compiled, a list otherwise) indexed by the names below: the attitude quaternion and gyro bias
of ``attitude.MahonyFilter``, the means and covariances of ``position_kf.PositionKf``, and
what the estimator carries between propagations. ``c`` holds the constants.

``propagate`` is, in order: the mean rate and specific force over the batch, Mahony's update
(Mahony, Hamel & Pflimlin 2008; the equations are in ``attitude.py``), the specific force to
NED plus gravity, the position mean predicted under it, the low-passed kinematic acceleration,
and the history entry for delayed measurements. The reasons for each step are in
``estimator.py`` (``Estimator._propagate``), where this used to be written out.
"""

from __future__ import annotations

import math

# ---- the state vector
(W, X, Y, Z, BX, BY, BZ,  # attitude q_ned_frd, gyro bias [rad/s]
 PX, PY, PZ, VX, VY, VZ, ABX, ABY, ABZ,  # position, velocity, accelerometer bias (NED)
 KN, KE, KD,  # low-passed kinematic acceleration (NED)
 LVX, LVY, LVZ,  # the velocity at the last propagation
 AN, AE, AD,  # the last R f + g (accelerometer bias not removed)
 RX, RY, RZ) = range(28)  # the published body rate: newest gyro sample minus the bias
# Covariance of axis a (north, east, down) of [p, v, b]: P00 … P22 at COV + 6 a + (0 … 5).
COV = 28
P00, P01, P02, P11, P12, P22 = range(6)
N_STATE = COV + 18

# ---- constants: gravity, the Mahony filter's, the position filter's (noise densities
# squared, the innovation gate in σ squared, the accelerometer-bias limit)
(G, ACC_GATE, BIAS_MAX, KP, KI, KP_ALIGN, ACC_LPF, REST_LO2, REST_HI2, QA, QB, GATE2,
 ACC_BIAS_MAX) = range(13)
N_CONST = 13


def quat_advance(w: float, qx: float, qy: float, qz: float, rx: float, ry: float, rz: float,
                 h: float) -> tuple[float, float, float, float]:
    """q + h · q ⊗ (0, ω), renormalised: the first-order attitude step over 2h at body rate ω
    (rad/s). Shared by ``propagate`` and ``extrapolate``; callable from their compiled forms
    (``callable_from_kernels``)."""
    nw = w + h * (-qx * rx - qy * ry - qz * rz)
    nx = qx + h * (w * rx + qy * rz - qz * ry)
    ny = qy + h * (w * ry - qx * rz + qz * rx)
    nz = qz + h * (w * rz + qx * ry - qy * rx)
    inv = 1.0 / math.sqrt(nw * nw + nx * nx + ny * ny + nz * nz)
    return nw * inv, nx * inv, ny * inv, nz * inv


def coast(px: float, py: float, pz: float, vx: float, vy: float, vz: float,
          an: float, ae: float, ad: float, d: float) -> tuple[float, float, float, float, float, float]:
    """Position and velocity (NED) carried ``d`` s on at the constant acceleration (an, ae, ad):
    the extrapolation past the last IMU sample and the history's replay to a fix's time.
    Callable from the compiled kernels (``callable_from_kernels``)."""
    h = 0.5 * d * d
    return (px + (vx * d + an * h), py + (vy * d + ae * h), pz + (vz * d + ad * h),
            vx + an * d, vy + ae * d, vz + ad * d)


def feed_bias(x, k: float, ex: float, ey: float, ez: float, lim: float) -> None:
    """The gyro bias in ``x`` moved by −k · e and clamped to ±lim per axis (in place): the
    integral term of the Mahony update and of the heading correction (``attitude.py``).
    A change here needs the kernels of both files recompiled (touch them: numba's cache
    checks only the entry's own file)."""
    bx = x[BX] - k * ex
    by = x[BY] - k * ey
    bz = x[BZ] - k * ez
    x[BX] = lim if bx > lim else -lim if bx < -lim else bx
    x[BY] = lim if by > lim else -lim if by < -lim else by
    x[BZ] = lim if bz > lim else -lim if bz < -lim else bz


def propagate(
    x, c, sgx: float, sgy: float, sgz: float, sax: float, say: float, saz: float,
    dt: float, n: int, lx: float, ly: float, lz: float, anchored: bool, aligning: bool,
) -> tuple[float, float, float, float, float, float, float, float, float, float, float]:
    """Propagate ``x`` over an IMU batch of ``n`` raw samples and ``dt`` s (Σ gyro·dt and
    Σ accel·dt given); ``(lx, ly, lz)`` the newest gyro sample. ``anchored``: the position
    filter is held by fixes (its kinematic acceleration is the Mahony reference);
    ``aligning``: inside the alignment window (at rest: boosted gain, no bias integration).
    Returns the history entry (p, v, yaw, bias-free NED acceleration, yaw rate)."""
    inv = 1.0 / dt
    # Mean rate and specific force over the interval (the delta angle / velocity over dt).
    gx, gy, gz = sgx * inv, sgy * inv, sgz * inv
    ax, ay, az = sax * inv, say * inv, saz * inv
    # The mean specific force belongs to the body frame at the interval's centroid, c before
    # its end (see Estimator._propagate): carried by −ω × f to the frame each consumer pairs
    # it with.
    cc = 0.5 * (dt - dt / n)
    wfx = cc * (gy * az - gz * ay)
    wfy = cc * (gz * ax - gx * az)
    wfz = cc * (gx * ay - gy * ax)
    g0 = c[G]
    # Expected specific force in NED: a_kin − g while anchored by fixes, else plain gravity.
    if anchored:
        rn, re, rd = x[KN], x[KE], x[KD] - g0
    else:
        rn, re, rd = 0.0, 0.0, -g0
    fn2 = ax * ax + ay * ay + az * az
    if aligning and c[REST_LO2] < fn2 < c[REST_HI2] and gx * gx + gy * gy + gz * gz < 0.01:
        kp, ki = c[KP_ALIGN], 0.0
    else:
        kp, ki = c[KP], c[KI]

    # ---- Mahony: e = v × v̂ (weighted by how far |f| departs from |r|), ω = ω_gyro − b̂ + k_P e
    fx, fy, fz = ax + wfx, ay + wfy, az + wfz
    w, qx, qy, qz = x[W], x[X], x[Y], x[Z]
    ex = ey = ez = 0.0
    fn = math.sqrt(fx * fx + fy * fy + fz * fz)
    refn = math.sqrt(rn * rn + re * re + rd * rd)
    if fn > 1e-3 and refn > 1e-3:
        dev = abs(fn - refn)
        gate = c[ACC_GATE]
        if dev < gate:
            weight = (1.0 - dev / gate) / (fn * refn)
            # predicted specific force in body: R^T r (rotate by q*)
            tx = 2.0 * (-qy * rd + qz * re)
            ty = 2.0 * (-qz * rn + qx * rd)
            tz = 2.0 * (-qx * re + qy * rn)
            ux = rn + w * tx + (-qy * tz + qz * ty)
            uy = re + w * ty + (-qz * tx + qx * tz)
            uz = rd + w * tz + (-qx * ty + qy * tx)
            ex = (fy * uz - fz * uy) * weight
            ey = (fz * ux - fx * uz) * weight
            ez = (fx * uy - fy * ux) * weight
    if ki > 0.0:  # ḃ = −k_I e, clamped
        feed_bias(x, ki * dt, ex, ey, ez, c[BIAS_MAX])
    ox = gx - x[BX] + kp * ex
    oy = gy - x[BY] + kp * ey
    oz = gz - x[BZ] + kp * ez
    h = 0.5 * dt
    # q ⊗ (0, ω) · dt/2, first order, then renormalise (error ~θ³/12 per step, θ = |ω| dt:
    # 5e-9 rad at 1 rad/s over the 4 ms the estimator propagates)
    w, qx, qy, qz = quat_advance(w, qx, qy, qz, ox, oy, oz, h)
    x[W], x[X], x[Y], x[Z] = w, qx, qy, qz
    # Published rate: the newest gyro sample minus the bias (no averaging delay).
    x[RX], x[RY], x[RZ] = lx - x[BX], ly - x[BY], lz - x[BZ]

    # ---- position: specific force (at the end attitude) to NED (q ⊗ f ⊗ q*), plus gravity
    fx, fy, fz = ax - wfx, ay - wfy, az - wfz
    tx = 2.0 * (qy * fz - qz * fy)
    ty = 2.0 * (qz * fx - qx * fz)
    tz = 2.0 * (qx * fy - qy * fx)
    an = fx + w * tx + (qy * tz - qz * ty)
    ae = fy + w * ty + (qz * tx - qx * tz)
    ad = fz + w * tz + (qx * ty - qy * tx) + g0
    # the mean, under the acceleration less the bias
    bax, bay, baz = an - x[ABX], ae - x[ABY], ad - x[ABZ]
    h = 0.5 * dt * dt
    x[PX] += x[VX] * dt + bax * h
    x[PY] += x[VY] * dt + bay * h
    x[PZ] += x[VZ] * dt + baz * h
    vx = x[VX] + bax * dt
    vy = x[VY] + bay * dt
    vz = x[VZ] + baz * dt
    x[VX], x[VY], x[VZ] = vx, vy, vz
    # Kinematic acceleration: low-passed derivative of the filter's velocity, corrections
    # included (that is what anchors it to the fixes rather than to the attitude).
    lpf = c[ACC_LPF]
    kn, ke, kd = x[KN], x[KE], x[KD]
    x[KN] = kn + lpf * ((vx - x[LVX]) - kn * dt)
    x[KE] = ke + lpf * ((vy - x[LVY]) - ke * dt)
    x[KD] = kd + lpf * ((vz - x[LVZ]) - kd * dt)
    x[LVX], x[LVY], x[LVZ] = vx, vy, vz
    x[AN], x[AE], x[AD] = an, ae, ad
    # With the state, its rates (bias-free NED acceleration, Euler yaw rate
    # ψ̇ = (R₃₂ q + R₃₃ r) / (1 − R₃₁²)): delayed samples fall between propagations.
    r31 = 2.0 * (qx * qz - w * qy)
    cos2 = 1.0 - r31 * r31
    yaw_rate = 0.0 if cos2 < 1e-6 else (
        2.0 * (qy * qz + w * qx) * (gy - x[BY]) + (1.0 - 2.0 * (qx * qx + qy * qy)) * (gz - x[BZ])) / cos2
    return (x[PX], x[PY], x[PZ], vx, vy, vz,
            math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz)),
            an - x[ABX], ae - x[ABY], ad - x[ABZ], yaw_rate)


def propagate_sample(
    x, c, gx: float, gy: float, gz: float, ax: float, ay: float, az: float, dt: float, n: int,
    anchored: bool, aligning: bool,
) -> tuple[float, float, float, float, float, float, float, float, float, float, float]:
    """:func:`propagate` over a batch that is one sample (rates ``g``, specific force ``a``,
    ``dt`` s, ``n`` raw samples): its sums are 0.0 + x·dt, as accumulated from zero, and the
    newest gyro sample is its own."""
    return propagate(x, c, 0.0 + gx * dt, 0.0 + gy * dt, 0.0 + gz * dt, 0.0 + ax * dt, 0.0 + ay * dt,
                     0.0 + az * dt, dt, n, gx, gy, gz, anchored, aligning)


def extrapolate(x, d: float) -> tuple[float, float, float, float, float, float, float, float,
                                       float, float, float, float, float, float]:
    """Position, velocity, attitude, body rate and yaw ``d`` s past the newest sample (``d``
    may be 0), from the last acceleration and rate."""
    px, py, pz, vx, vy, vz = x[PX], x[PY], x[PZ], x[VX], x[VY], x[VZ]
    w, qx, qy, qz = x[W], x[X], x[Y], x[Z]
    rx, ry, rz = x[RX], x[RY], x[RZ]
    if d > 0.0:
        px, py, pz, vx, vy, vz = coast(px, py, pz, vx, vy, vz,
                                       x[AN] - x[ABX], x[AE] - x[ABY], x[AD] - x[ABZ], d)
        w, qx, qy, qz = quat_advance(w, qx, qy, qz, rx, ry, rz, 0.5 * d)
    yaw = math.atan2(2.0 * (w * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
    return px, py, pz, vx, vy, vz, w, qx, qy, qz, rx, ry, rz, yaw


def vector_field(i: int) -> property:
    """An attribute stored in entry ``i`` of the owner's state vector ``_s`` (read as a float)."""

    def get(self) -> float:
        return float(self._s[i])

    def set_(self, v: float) -> None:
        self._s[i] = v

    return property(get, set_)
