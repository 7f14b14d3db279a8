"""A C⁶ spline through waypoints (degree-7 B-spline), open or closed, NED metres.

Why degree 7: TFL's fourth derivative of the projection ϖ contains σ⁽⁵⁾, so the path must be
C⁵ for the rotor commands to be continuous; an interpolating B-spline of degree k is C^(k−1),
and degree 7 is the smallest odd degree that gives C⁵ (C⁶ in fact). Cubic is not enough.

Native parameter: chord length (cumulative distance between waypoints), so |σ′| ≈ 1; the
exact arc length comes from ``curves.ArcTable``. Open splines take σ″ = σ‴ = σ⁗ = 0 at both
ends (they start and end straight); closed ones are periodic (all derivatives match).

Set-up uses scipy (``make_interp_spline``); each polynomial piece is then stored as Taylor
coefficients about its midpoint, so evaluation in the control loop is plain-float Horner.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from mission.paths.curves import ArcTable, PathError, Vec3, _check_tangent

DEGREE = 7
_SAMPLES_PER_SEGMENT = 16


@dataclass(frozen=True, slots=True, kw_only=True)
class WaypointSpline:
    """Degree-7 interpolating spline through ``waypoints_ned_m`` (≥ 2 open, ≥ 3 closed)."""

    waypoints_ned_m: tuple[Vec3, ...]
    closed: bool = False
    period: float | None = field(default=None, init=False)
    unit_speed: bool = field(default=False, init=False)
    _knots: tuple[float, ...] = field(default=(), init=False, repr=False)
    _mid: tuple[float, ...] = field(default=(), init=False, repr=False)
    # _coef[seg][order][dim] = Taylor coefficients (ascending) of d^order σ_dim / dλ^order
    _coef: tuple = field(default=(), init=False, repr=False)
    _table: ArcTable = field(init=False, repr=False)  # set in __post_init__
    _samples: tuple[tuple[float, Vec3], ...] = field(default=(), init=False, repr=False)

    def __post_init__(self) -> None:
        pts = np.asarray(self.waypoints_ned_m, dtype=float)
        if pts.ndim != 2 or pts.shape[1] != 3:
            raise PathError("spline: waypoints_ned_m must be a list of [n, e, d] points")
        if not np.all(np.isfinite(pts)):
            raise PathError("spline: waypoints must be finite")
        if self.closed:
            if len(pts) < 3:
                raise PathError("spline: a closed spline needs at least 3 waypoints")
            if np.linalg.norm(pts[0] - pts[-1]) > 1e-9:
                pts = np.vstack([pts, pts[:1]])
        elif len(pts) < 2:
            raise PathError("spline: an open spline needs at least 2 waypoints")
        chords = np.linalg.norm(np.diff(pts, axis=0), axis=1)
        if np.any(chords < 1e-6):
            bad = int(np.argmin(chords))
            raise PathError(f"spline: waypoints {bad} and {bad + 1} coincide")
        u = np.concatenate([[0.0], np.cumsum(chords)])
        from scipy.interpolate import make_interp_spline  # lazy: ~1 s to import, set-up only

        if self.closed:
            bspl = make_interp_spline(u, pts, k=DEGREE, bc_type="periodic")
        else:
            z = np.zeros(3)
            ends = [(2, z), (3, z), (4, z)]
            bspl = make_interp_spline(u, pts, k=DEGREE, bc_type=(ends, ends))
        coef, mids = [], []
        for a, b in zip(u[:-1], u[1:]):
            m = 0.5 * (a + b)
            taylor = [bspl(m, nu=j) / math.factorial(j) for j in range(DEGREE + 1)]  # each (3,)
            per_order = []
            for order in range(6):
                dims = []
                for d in range(3):
                    c = [float(taylor[j][d]) for j in range(DEGREE + 1)]
                    for _ in range(order):
                        c = [k * c[k] for k in range(1, len(c))] or [0.0]
                    dims.append(tuple(c))
                per_order.append(tuple(dims))
            coef.append(tuple(per_order))
            mids.append(float(m))
        object.__setattr__(self, "_knots", tuple(float(x) for x in u))
        object.__setattr__(self, "_mid", tuple(mids))
        object.__setattr__(self, "_coef", tuple(coef))
        if self.closed:
            object.__setattr__(self, "period", float(u[-1]))
        samples = []
        for i, (a, b) in enumerate(zip(u[:-1], u[1:])):
            for j in range(_SAMPLES_PER_SEGMENT):
                lam = float(a + (b - a) * j / _SAMPLES_PER_SEGMENT)
                dv = self.derivs(lam, 1)
                _check_tangent(dv[1], f"spline segment {i}")
                samples.append((lam, dv[0]))
        object.__setattr__(self, "_samples", tuple(samples))
        grid = []
        for a, b in zip(u[:-1], u[1:]):
            grid += [float(a + (b - a) * j / 8) for j in range(8)]
        grid.append(float(u[-1]))
        object.__setattr__(self, "_table", ArcTable(tuple(grid), self._speed))

    def _segment(self, lam: float) -> int:
        k = self._knots
        lo, hi = 0, len(k) - 2
        if lam <= k[0]:
            return 0
        if lam >= k[-1]:
            return hi
        while lo < hi:
            mid = (lo + hi + 1) // 2
            if k[mid] <= lam:
                lo = mid
            else:
                hi = mid - 1
        return lo

    def _speed(self, lam: float) -> float:
        d1 = self.derivs(lam, 1)[1]
        return math.sqrt(d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2])

    @property
    def param_range(self) -> tuple[float, float]:
        return (self._knots[0], self._knots[-1])

    @property
    def length_m(self) -> float:
        return self._table.cum[-1]

    def _wrap(self, lam: float) -> tuple[float, int]:
        if not self.closed:
            return lam, 0
        p = self.period
        assert p is not None  # a closed curve has its period
        k = math.floor(lam / p)
        return lam - k * p, k

    def derivs(self, lam: float, order: int = 5) -> tuple[Vec3, ...]:
        x, _ = self._wrap(lam)
        i = self._segment(x)
        h = x - self._mid[i]
        out = []
        for per_dim in self._coef[i][: order + 1]:
            v = []
            for c in per_dim:
                acc = 0.0
                for cj in reversed(c):
                    acc = acc * h + cj
                v.append(acc)
            out.append((v[0], v[1], v[2]))
        return tuple(out)

    def arc_length(self, lam: float) -> float:
        x, k = self._wrap(lam)
        return k * self.length_m + self._table.s(x)

    def param_at_arc(self, s_m: float) -> float:
        if self.closed:
            L, p = self.length_m, self.period
            assert p is not None  # a closed curve has its period
            k = math.floor(s_m / L)
            return k * p + self._table.lam(s_m - k * L)
        return self._table.lam(s_m)

    def seeds(self, p: Vec3) -> tuple[float, ...]:
        best = sorted(self._samples, key=lambda s: math.dist(s[1], p))[:3]
        return tuple(lam for lam, _ in best)
