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

from quadsitl.estimation.propagation import ABX, ABY, ABZ, N_STATE, PX, PY, PZ, VX, VY, VZ, vector_field


class AxisKf:
    """Covariance of one axis (the means live in :class:`PositionKf` for speed)."""

    __slots__ = ("p00", "p01", "p02", "p11", "p12", "p22", "qa", "qb")

    def __init__(self, *, pos_std_m: float, vel_std_m_s: float, bias_std_m_s2: float,
                 accel_noise: float, bias_noise: float) -> None:
        self.p00, self.p11, self.p22 = pos_std_m**2, vel_std_m_s**2, bias_std_m_s2**2
        self.p01 = self.p02 = self.p12 = 0.0
        self.qa = accel_noise**2
        self.qb = bias_noise**2

    def propagate(self, t_s: float) -> None:
        if t_s <= 0.0:
            return
        T = t_s
        c = -0.5 * T * T
        p00, p01, p02, p11, p12, p22 = self.p00, self.p01, self.p02, self.p11, self.p12, self.p22
        # A = Φ P
        a00 = p00 + T * p01 + c * p02
        a01 = p01 + T * p11 + c * p12
        a02 = p02 + T * p12 + c * p22
        a11 = p11 - T * p12
        a12 = p12 - T * p22
        # P' = A Φᵀ + Q
        T2 = T * T
        T3 = T2 * T
        qa, qb = self.qa, self.qb
        self.p00 = a00 + T * a01 + c * a02 + qa * T3 / 3.0 + qb * T3 * T2 / 20.0
        self.p01 = a01 - T * a02 + qa * T2 / 2.0 + qb * T2 * T2 / 8.0
        self.p02 = a02 - qb * T3 / 6.0
        self.p11 = a11 - T * a12 + qa * T + qb * T3 / 3.0
        self.p12 = a12 - qb * T2 / 2.0
        self.p22 = p22 + qb * T

    def gain_pos(self, r: float) -> tuple[float, float, float, float]:
        """Kalman gain and innovation variance for a position measurement of variance r."""
        s = self.p00 + r
        return self.p00 / s, self.p01 / s, self.p02 / s, s

    def gain_vel(self, r: float) -> tuple[float, float, float, float]:
        s = self.p11 + r
        return self.p01 / s, self.p11 / s, self.p12 / s, s

    def update_pos(self, s: float) -> None:
        """P ← P − P h hᵀ P / s with h = e_p."""
        p00, p01, p02 = self.p00, self.p01, self.p02
        inv = 1.0 / s
        self.p00 = p00 - p00 * p00 * inv
        self.p01 = self.p01 - p00 * p01 * inv
        self.p02 = self.p02 - p00 * p02 * inv
        self.p11 = self.p11 - p01 * p01 * inv
        self.p12 = self.p12 - p01 * p02 * inv
        self.p22 = self.p22 - p02 * p02 * inv

    def update_vel(self, s: float) -> None:
        p01, p11, p12 = self.p01, self.p11, self.p12
        inv = 1.0 / s
        self.p00 = self.p00 - p01 * p01 * inv
        self.p01 = p01 - p01 * p11 * inv
        self.p02 = self.p02 - p01 * p12 * inv
        self.p11 = p11 - p11 * p11 * inv
        self.p12 = p12 - p11 * p12 * inv
        self.p22 = self.p22 - p12 * p12 * inv

    def reset(self, *, pos_var: float | None = None, vel_var: float | None = None) -> None:
        """Decorrelate after a state reset (position or velocity set from a fix)."""
        if pos_var is not None:
            self.p00, self.p01, self.p02 = pos_var, 0.0, 0.0
        if vel_var is not None:
            self.p01, self.p11, self.p12 = 0.0, vel_var, 0.0


class PositionKf:
    """Means of the three axes plus their covariances; see the module docstring."""

    __slots__ = ("_s", "axes", "bias_max")
    px, py, pz = vector_field(PX), vector_field(PY), vector_field(PZ)
    vx, vy, vz = vector_field(VX), vector_field(VY), vector_field(VZ)
    bx, by, bz = vector_field(ABX), vector_field(ABY), vector_field(ABZ)

    def __init__(self, pos_ned_m: tuple[float, float, float], state=None, *, pos_std_m: float,
                 vel_std_m_s: float, bias_std_m_s2: float, accel_noise: float,
                 bias_noise: float, bias_max_m_s2: float) -> None:
        """``state``: the estimator's state vector, where the means live (own when None)."""
        self._s = [0.0] * N_STATE if state is None else state
        self.px, self.py, self.pz = (float(v) for v in pos_ned_m)
        self.vx = self.vy = self.vz = 0.0
        self.bx = self.by = self.bz = 0.0
        self.bias_max = bias_max_m_s2
        self.axes = tuple(
            AxisKf(pos_std_m=pos_std_m, vel_std_m_s=vel_std_m_s, bias_std_m_s2=bias_std_m_s2,
                   accel_noise=accel_noise, bias_noise=bias_noise)
            for _ in range(3)
        )

    def apply(self, axis: int, dp: float, dv: float, db: float) -> None:
        """Add a correction (already carried to the filter's current time) to one axis."""
        lim = self.bias_max
        if axis == 0:
            self.px += dp
            self.vx += dv
            b = self.bx + db
            self.bx = lim if b > lim else -lim if b < -lim else b
        elif axis == 1:
            self.py += dp
            self.vy += dv
            b = self.by + db
            self.by = lim if b > lim else -lim if b < -lim else b
        else:
            self.pz += dp
            self.vz += dv
            b = self.bz + db
            self.bz = lim if b > lim else -lim if b < -lim else b
