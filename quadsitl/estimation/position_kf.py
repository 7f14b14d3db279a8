"""Position/velocity Kalman filter: three independent NED axes, each with state [p, v, b].

Frames and units: NED, metres, m/s, m/s². ``b`` is an accelerometer bias expressed in NED
(slowly varying: it also soaks up a gravity or attitude mismatch).

Per axis, driven by the accelerometer rotated to NED plus gravity (``a``)::

    ṗ = v ,  v̇ = a − b + w_a ,  ḃ = w_b       (w_a, w_b white, densities σ_a², σ_b²)

Discretised exactly over any interval T: ``Φ = [[1, T, −T²/2], [0, 1, −T], [0, 0, 1]]`` and

    Q = σ_a² [[T³/3, T²/2, 0], [T²/2, T, 0], [0, 0, 0]]
      + σ_b² [[T⁵/20, T⁴/8, −T³/6], [T⁴/8, T³/3, −T²/2], [−T³/6, −T²/2, T]].

The mean is propagated on every IMU batch (six multiply-adds, in ``propagation.propagate``,
on the estimator's state vector where the means live); the covariance only when a
measurement arrives, over the whole interval since the last one (exact for this
time-invariant model, and much cheaper). Measurements are scalar (a position or a velocity
component), so the update is a rank-one correction in plain floats.
"""

from __future__ import annotations

from quadsitl.estimation.propagation import (
    ABX,
    ABY,
    ABZ,
    ACC_BIAS_MAX,
    COV,
    GATE2,
    N_STATE,
    P00,
    P01,
    P02,
    P11,
    P12,
    P22,
    PX,
    PY,
    PZ,
    QA,
    QB,
    VX,
    VY,
    VZ,
    vector_field,
)


def propagate_covariance(x, c, t_s: float) -> None:
    """P ← Φ P Φᵀ + Q over ``t_s`` for the three axes (the exact discretisation above)."""
    if t_s <= 0.0:
        return
    T = t_s
    cc = -0.5 * T * T
    T2 = T * T
    T3 = T2 * T
    qa, qb = c[QA], c[QB]
    for axis in range(3):
        i = COV + 6 * axis
        p00, p01, p02, p11, p12, p22 = x[i + P00], x[i + P01], x[i + P02], x[i + P11], x[i + P12], x[i + P22]
        # A = Φ P
        a00 = p00 + T * p01 + cc * p02
        a01 = p01 + T * p11 + cc * p12
        a02 = p02 + T * p12 + cc * p22
        a11 = p11 - T * p12
        a12 = p12 - T * p22
        # P' = A Φᵀ + Q
        x[i + P00] = a00 + T * a01 + cc * a02 + qa * T3 / 3.0 + qb * T3 * T2 / 20.0
        x[i + P01] = a01 - T * a02 + qa * T2 / 2.0 + qb * T2 * T2 / 8.0
        x[i + P02] = a02 - qb * T3 / 6.0
        x[i + P11] = a11 - T * a12 + qa * T + qb * T3 / 3.0
        x[i + P12] = a12 - qb * T2 / 2.0
        x[i + P22] = p22 + qb * T


def correct(x, c, axis: int, kind: int, innov: float, r: float, delay_s: float,
            gate: bool) -> tuple[bool, float, float, float]:
    """Scalar update of one axis from a measurement of its position (``kind`` 0) or velocity
    (1) of variance ``r``, made ``delay_s`` ago: the Kalman gain, the innovation gate (when
    ``gate``), the correction carried to now through Φ(delay), and P ← P − P h hᵀ P / s.
    Returns whether it was applied and the correction (Δp, Δv, Δb) at the measurement time."""
    i = COV + 6 * axis
    p00, p01, p02, p11, p12, p22 = x[i + P00], x[i + P01], x[i + P02], x[i + P11], x[i + P12], x[i + P22]
    if kind == 0:
        s = p00 + r
        k0, k1, k2 = p00 / s, p01 / s, p02 / s
    else:
        s = p11 + r
        k0, k1, k2 = p01 / s, p11 / s, p12 / s
    if gate and innov * innov > c[GATE2] * s:
        return False, 0.0, 0.0, 0.0
    dp, dv, db = k0 * innov, k1 * innov, k2 * innov
    d = delay_s
    x[PX + axis] += dp + dv * d - 0.5 * db * d * d
    x[VX + axis] += dv - db * d
    lim = c[ACC_BIAS_MAX]
    b = x[ABX + axis] + db
    x[ABX + axis] = lim if b > lim else -lim if b < -lim else b
    inv = 1.0 / s
    # P ← P − (P h)(P h)ᵀ / s, with P h the covariance's column of the measured state
    c0, c1, c2 = (p00, p01, p02) if kind == 0 else (p01, p11, p12)  # h = e_p, else h = e_v
    x[i + P00] = p00 - c0 * c0 * inv
    x[i + P01] = p01 - c0 * c1 * inv
    x[i + P02] = p02 - c0 * c2 * inv
    x[i + P11] = p11 - c1 * c1 * inv
    x[i + P12] = p12 - c1 * c2 * inv
    x[i + P22] = p22 - c2 * c2 * inv
    return True, dp, dv, db


def correct_axes(x, c, kind: int, innov0: float, innov1: float, innov2: float, r: float,
                 delay_s: float, gate: bool) -> tuple:
    """``correct`` of the three axes in turn (north, east, down), one measurement of each of
    the same kind and variance (a fix's position, or its velocity): one call for the three.
    Returns ``correct``'s four values per axis, in axis order (12 values)."""
    ok0, dp0, dv0, db0 = correct(x, c, 0, kind, innov0, r, delay_s, gate)
    ok1, dp1, dv1, db1 = correct(x, c, 1, kind, innov1, r, delay_s, gate)
    ok2, dp2, dv2, db2 = correct(x, c, 2, kind, innov2, r, delay_s, gate)
    return ok0, dp0, dv0, db0, ok1, dp1, dv1, db1, ok2, dp2, dv2, db2


class PositionKf:
    """The means and covariances of the three axes, in the estimator's state vector."""

    __slots__ = ("_s",)
    px, py, pz = vector_field(PX), vector_field(PY), vector_field(PZ)
    vx, vy, vz = vector_field(VX), vector_field(VY), vector_field(VZ)
    bx, by, bz = vector_field(ABX), vector_field(ABY), vector_field(ABZ)

    def __init__(self, pos_ned_m: tuple[float, float, float], state=None, *, pos_std_m: float,
                 vel_std_m_s: float, bias_std_m_s2: float) -> None:
        """``state``: the estimator's state vector (own when None)."""
        self._s = [0.0] * N_STATE if state is None else state
        self.px, self.py, self.pz = (float(v) for v in pos_ned_m)
        self.vx = self.vy = self.vz = 0.0
        self.bx = self.by = self.bz = 0.0
        for axis in range(3):
            i = COV + 6 * axis
            self._s[i + P00], self._s[i + P11], self._s[i + P22] = pos_std_m**2, vel_std_m_s**2, bias_std_m_s2**2
            self._s[i + P01] = self._s[i + P02] = self._s[i + P12] = 0.0

    def reset(self, *, pos_var: float | None = None, vel_var: float | None = None) -> None:
        """Decorrelate every axis after a state reset (position or velocity set from a fix)."""
        x = self._s
        for axis in range(3):
            i = COV + 6 * axis
            if pos_var is not None:
                x[i + P00], x[i + P01], x[i + P02] = pos_var, 0.0, 0.0
            if vel_var is not None:
                x[i + P01], x[i + P11], x[i + P12] = 0.0, vel_var, 0.0
