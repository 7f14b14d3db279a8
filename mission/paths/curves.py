"""Regular curves σ(λ) in NED with derivatives to 5th order, and their arc length.

Each curve has a *native parameter* λ. For the line, circle and helix λ is the arc length
(``unit_speed = True``). For the paper's polynomial graph curve (TFL paper §VI:
x = λ, y = a₄λ⁴ + … + a₀, z = const) λ is the NED x coordinate, and for the waypoint spline
(``mission.paths.spline``) it is the chord-length knot parameter; both carry an exact
arc-length map ``arc_length(λ)`` (Gauss–Legendre on a table) and its inverse
``param_at_arc(s)``. Controllers work in arc length; the native parameter is internal.

Protocol every curve implements (plain floats, the controller calls it every tick):

- ``derivs(lam, order) -> tuple[Vec3, ...]``: (σ, σ′, …, σ⁽ᵒʳᵈᵉʳ⁾), derivatives in λ, order ≤ 5;
- ``closed`` / ``period`` (native-parameter period of a closed curve, else ``None``);
- ``param_range``: (lo, hi) of the native parameter on an open curve (may be ±inf);
- ``length_m``: arc length of one lap (closed) or of the whole domain (open; may be inf);
- ``arc_length(lam)``, ``param_at_arc(s_m)``: for closed curves λ is unwrapped (λ + k·period
  maps to s + k·length_m);
- ``seeds(p) -> tuple[float, ...]``: native parameters to start a global projection search
  from (see ``mission.paths.projection``);
- ``kernel_data`` / ``kernel_arrays``: the curve as flat data for the per-tick kernels
  (``mission.paths.kernel``), as tuples and as float64 arrays.

Frames: NED metres. A curve whose tangent is vertical somewhere is refused (the TFL
transverse frame is built from the tangent and the vertical, see ``mission.paths.frame``).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Protocol

from mission.paths import kernel as _k
from mission.paths.kernel import set_kernel_data

Vec3 = tuple[float, float, float]


class Curve(Protocol):
    """The curve protocol above, for the type checker (every curve here has it)."""

    @property
    def closed(self) -> bool: ...
    @property
    def period(self) -> float | None: ...
    @property
    def unit_speed(self) -> bool: ...
    @property
    def param_range(self) -> tuple[float, float]: ...
    @property
    def length_m(self) -> float: ...
    @property
    def kernel_data(self) -> tuple: ...  # the curve as data (``mission.paths.kernel``), tuples
    @property
    def kernel_arrays(self) -> tuple: ...  # the same as float64 arrays, for compiled kernels
    def derivs(self, lam: float, order: int = 5) -> tuple[Vec3, ...]: ...
    def arc_length(self, lam: float) -> float: ...
    def param_at_arc(self, s_m: float) -> float: ...
    def seeds(self, p: Vec3) -> tuple[float, ...]: ...

# 5-point Gauss–Legendre nodes/weights on [0, 1].
_GL_X = (0.04691007703066802, 0.23076534494715845, 0.5, 0.7692346550528415, 0.9530899229693319)
_GL_W = (0.11846344252809454, 0.23931433524968324, 0.28444444444444444, 0.23931433524968324,
         0.11846344252809454)

MIN_HORIZONTAL_TANGENT = 0.05  # |t_horizontal| below this: frame from tangent and vertical fails


class PathError(ValueError):
    """A path cannot be built as specified (degenerate, vertical tangent, bad waypoints)."""


def _norm(v: Vec3) -> float:
    return math.sqrt(v[0] * v[0] + v[1] * v[1] + v[2] * v[2])


def _check_tangent(d1: Vec3, where: str) -> None:
    n = _norm(d1)
    if n < 1e-9:
        raise PathError(f"{where}: curve is not regular (σ′ = 0)")
    if math.hypot(d1[0], d1[1]) / n < MIN_HORIZONTAL_TANGENT:
        raise PathError(f"{where}: tangent is (nearly) vertical; the transverse frame needs a horizontal component")


@dataclass(frozen=True, slots=True, kw_only=True)
class Line:
    """σ(s) = origin + s·d̂, s ∈ ℝ (arc length)."""

    origin_ned_m: Vec3
    direction_ned: Vec3
    closed: bool = field(default=False, init=False)
    period: float | None = field(default=None, init=False)
    unit_speed: bool = field(default=True, init=False)
    kernel_data: tuple = field(default=(), init=False, repr=False, compare=False)  # ``kernel``
    kernel_arrays: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        n = _norm(self.direction_ned)
        if n < 1e-9:
            raise PathError("line: direction must be non-zero")
        dn, de, dd = self.direction_ned
        d = (dn / n, de / n, dd / n)
        _check_tangent(d, "line")
        object.__setattr__(self, "direction_ned", d)
        o = self.origin_ned_m
        set_kernel_data(self, (_k.LINE, (float(o[0]), float(o[1]), float(o[2])) + d)
                           + (_k._NONE,) * 5)

    @property
    def param_range(self) -> tuple[float, float]:
        return (-math.inf, math.inf)

    @property
    def length_m(self) -> float:
        return math.inf

    def derivs(self, lam: float, order: int = 5) -> tuple[Vec3, ...]:
        o, d = self.origin_ned_m, self.direction_ned
        out = [(o[0] + lam * d[0], o[1] + lam * d[1], o[2] + lam * d[2]), d]
        out += [(0.0, 0.0, 0.0)] * (order - 1)
        return tuple(out[: order + 1])

    def arc_length(self, lam: float) -> float:
        return lam

    def param_at_arc(self, s_m: float) -> float:
        return s_m

    def seeds(self, p: Vec3) -> tuple[float, ...]:
        o, d = self.origin_ned_m, self.direction_ned
        return ((p[0] - o[0]) * d[0] + (p[1] - o[1]) * d[1] + (p[2] - o[2]) * d[2],)


@dataclass(frozen=True, slots=True, kw_only=True)
class Helix:
    """Vertical-axis helix by arc length; ``climb_per_turn_m = 0`` gives a closed circle.

    σ(s) = centre + (r cos θ, r sin θ, −b θ) with θ = θ₀ ± s/ρ, ρ = √(r² + b²), b = climb/2π.
    Increasing θ runs north → east, i.e. clockwise seen from above in NED; ``clockwise=False``
    reverses it. Climb is upward (−z) along increasing s.
    """

    center_ned_m: Vec3
    radius_m: float
    climb_per_turn_m: float = 0.0
    clockwise: bool = True
    start_angle_rad: float = 0.0
    closed: bool = field(default=False, init=False)
    period: float | None = field(default=None, init=False)
    unit_speed: bool = field(default=True, init=False)
    _rho: float = field(default=0.0, init=False, repr=False)
    _b: float = field(default=0.0, init=False, repr=False)
    kernel_data: tuple = field(default=(), init=False, repr=False, compare=False)  # ``kernel``
    kernel_arrays: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.radius_m > 0.0:
            raise PathError("helix/circle: radius_m must be > 0")
        b = self.climb_per_turn_m / (2.0 * math.pi)
        rho = math.hypot(self.radius_m, b)
        if self.radius_m / rho < MIN_HORIZONTAL_TANGENT:
            raise PathError("helix: too steep (tangent nearly vertical)")
        object.__setattr__(self, "_b", b)
        object.__setattr__(self, "_rho", rho)
        if self.climb_per_turn_m == 0.0:
            object.__setattr__(self, "closed", True)
            object.__setattr__(self, "period", 2.0 * math.pi * rho)
        c = self.center_ned_m
        P = (float(c[0]), float(c[1]), float(c[2]), float(self.radius_m), b, rho,
             1.0 if self.clockwise else -1.0, float(self.start_angle_rad))
        set_kernel_data(self, (_k.HELIX, P) + (_k._NONE,) * 5)

    @property
    def param_range(self) -> tuple[float, float]:
        return (-math.inf, math.inf)

    @property
    def length_m(self) -> float:
        return 2.0 * math.pi * self._rho if self.closed else math.inf

    def derivs(self, lam: float, order: int = 5) -> tuple[Vec3, ...]:
        w = (1.0 if self.clockwise else -1.0) / self._rho
        th = self.start_angle_rad + w * lam
        c, s = math.cos(th), math.sin(th)
        r, b, cz = self.radius_m, self._b, self.center_ned_m
        out = [(cz[0] + r * c, cz[1] + r * s, cz[2] - b * lam / self._rho)]
        # d^k/dλ^k of (cos θ, sin θ) = w^k (cos(θ + kπ/2), sin(θ + kπ/2))
        cs = ((c, s), (-s, c), (-c, -s), (s, -c))
        wk = 1.0
        for k in range(1, order + 1):
            wk *= w
            ck, sk = cs[k % 4]
            out.append((r * wk * ck, r * wk * sk, -b / self._rho if k == 1 else 0.0))
        return tuple(out)

    def arc_length(self, lam: float) -> float:
        return lam

    def param_at_arc(self, s_m: float) -> float:
        return s_m

    def seeds(self, p: Vec3) -> tuple[float, ...]:
        # Angle of p about the axis, then every turn whose height is within reach.
        cz = self.center_ned_m
        th = math.atan2(p[1] - cz[1], p[0] - cz[0])
        sign = 1.0 if self.clockwise else -1.0
        base = sign * (th - self.start_angle_rad) * self._rho
        if self.closed:
            # the branch nearest λ = 0: atan2's (−π, π] against θ₀ put a point at the start
            # at λ = −L (a start bearing of 270°), and a follower engaging there flew a lap more
            base = math.remainder(base, self.length_m)
            return (base, base + 0.5 * self.length_m)
        turn = 2.0 * math.pi * self._rho
        lam_z = (cz[2] - p[2]) * self._rho / self._b  # the turn whose height matches p
        k0 = round((lam_z - base) / turn)
        return tuple(base + (k0 + k) * turn for k in (-1, 0, 1))


def Circle(*, center_ned_m: Vec3, radius_m: float, clockwise: bool = True,
           start_angle_rad: float = 0.0) -> Helix:
    """Horizontal circle (a closed helix with no climb), parameterised by arc length."""
    return Helix(center_ned_m=center_ned_m, radius_m=radius_m, climb_per_turn_m=0.0,
                 clockwise=clockwise, start_angle_rad=start_angle_rad)


class ArcTable:
    """Cumulative arc length of a curve on a grid of its native parameter (set-up only).

    ``s(λ) = table[i] + ∫_{grid[i]}^{λ} |σ′|`` with 5-point Gauss–Legendre; the grid spacing
    is small against the curve's features so the quadrature error is ~1e-10 m.
    """

    __slots__ = ("grid", "cum", "_speed")

    def __init__(self, grid: tuple[float, ...], speed, origin: float | None = None) -> None:
        """``origin``: native parameter where s = 0 (default: the first grid point)."""
        self.grid = grid
        self._speed = speed
        cum = [0.0]
        for a, b in zip(grid[:-1], grid[1:]):
            cum.append(cum[-1] + self._gl(a, b))
        self.cum = tuple(cum)
        if origin is not None:
            s0 = self.s(origin)
            self.cum = tuple(c - s0 for c in cum)

    def _gl(self, a: float, b: float) -> float:
        h = b - a
        sp = self._speed
        return h * sum(w * sp(a + x * h) for x, w in zip(_GL_X, _GL_W))

    def _index(self, lam: float) -> int:
        return _k.bisect(self.grid, len(self.grid), lam)

    def s(self, lam: float) -> float:
        i = self._index(lam)
        return self.cum[i] + self._gl(self.grid[i], lam)

    def lam(self, s_m: float) -> float:
        """Inverse by bisection on the table, then Newton (|σ′| > 0 on a regular curve)."""
        cum = self.cum
        lo = _k.bisect(cum, len(cum), s_m)
        g = self.grid
        frac = (s_m - cum[lo]) / max(cum[lo + 1] - cum[lo], 1e-300)
        lam = g[lo] + frac * (g[lo + 1] - g[lo])
        for _ in range(20):
            err = self.s(lam) - s_m
            step = err / self._speed(lam)
            lam -= step
            if abs(step) < 1e-13 * (1.0 + abs(lam)):
                break
        return lam


@dataclass(frozen=True, slots=True, kw_only=True)
class PolyGraph:
    """The TFL paper's curve: σ(λ) = (λ, a₀ + a₁λ + … + aₙλⁿ, z), native parameter λ = x.

    ``coeffs`` are (a₀, a₁, …) — lowest order first. The paper writes z up at 3 m; in NED
    that is ``z_m = -3``. Arc length is exact (quadrature) over ``x_range_m``; the curve is
    open and its domain is that range.
    """

    coeffs: tuple[float, ...]
    z_m: float
    x_range_m: tuple[float, float] = (-50.0, 50.0)
    closed: bool = field(default=False, init=False)
    period: float | None = field(default=None, init=False)
    unit_speed: bool = field(default=False, init=False)
    _dcoeffs: tuple[tuple[float, ...], ...] = field(default=(), init=False, repr=False)
    _table: ArcTable = field(init=False, repr=False)  # set in __post_init__
    kernel_data: tuple = field(default=(), init=False, repr=False, compare=False)  # ``kernel``
    kernel_arrays: tuple = field(default=(), init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        if not self.coeffs:
            raise PathError("poly_graph: coeffs must not be empty")
        lo, hi = self.x_range_m
        if not hi > lo:
            raise PathError("poly_graph: x_range_m must be increasing")
        ders = [tuple(float(c) for c in self.coeffs)]
        for _ in range(5):
            c = ders[-1]
            ders.append(tuple(k * c[k] for k in range(1, len(c))) or (0.0,))
        object.__setattr__(self, "_dcoeffs", tuple(ders))
        n = max(8, int(math.ceil((hi - lo) / 0.25)))
        grid = tuple(lo + (hi - lo) * i / n for i in range(n + 1))
        origin = min(max(0.0, lo), hi)  # s = 0 at x = 0 (or the nearest end of the range)
        object.__setattr__(self, "_table", ArcTable(grid, self._speed, origin))
        nc = len(ders[0])
        C = tuple(x for c in ders for x in c + (0.0,) * (nc - len(c)))  # each padded to nc
        set_kernel_data(self, (_k.POLY, (float(self.z_m), float(nc)), C, _k._NONE,
                                                 _k._NONE, self._table.grid, self._table.cum))

    def _poly(self, k: int, x: float) -> float:
        acc = 0.0
        for c in reversed(self._dcoeffs[k]):
            acc = acc * x + c
        return acc

    def _speed(self, x: float) -> float:
        d = self._poly(1, x)
        return math.sqrt(1.0 + d * d)

    @property
    def param_range(self) -> tuple[float, float]:
        return self.x_range_m

    @property
    def length_m(self) -> float:
        return self._table.cum[-1] - self._table.cum[0]

    def derivs(self, lam: float, order: int = 5) -> tuple[Vec3, ...]:
        out = [(lam, self._poly(0, lam), self.z_m), (1.0, self._poly(1, lam), 0.0)]
        for k in range(2, order + 1):
            out.append((0.0, self._poly(k, lam), 0.0))
        return tuple(out[: order + 1])

    def arc_length(self, lam: float) -> float:
        """S(λ) = ``_table.s(λ)``, through the installed kernel (``kernel.arc_length``)."""
        return _k.Installed.arc_length(_k.Installed.data(self), float(lam))

    def param_at_arc(self, s_m: float) -> float:
        return self._table.lam(s_m)

    def seeds(self, p: Vec3) -> tuple[float, ...]:
        # The closest point is within r = |p − σ(p_x)| of p, so its x is within r of p_x.
        x = p[0]
        r = math.dist(p, (x, self._poly(0, x), self.z_m))
        n = 16
        return tuple(x - r + 2.0 * r * i / n for i in range(n + 1))
