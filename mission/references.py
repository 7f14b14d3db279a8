"""Analytic trajectories: closed-form flat outputs with exact derivatives.

Each class implements ``mission.reference.Trajectory``. Positions are NED metres relative
to home (so an altitude of 2 m is z = −2). Every trajectory gives position with its exact
derivatives up to snap and yaw with its first two derivatives, in closed form (no finite
differences), because GPI feeds the snap forward (GPI paper, eq. 36–39).

Kinds (``trajectory_from_spec``, the scenario's ``reference:`` mapping):

``hover``     hold a point.
``step``      hold ``start_ned_m`` until ``t_step_s``, then the target: a setpoint that
              jumps (derivatives zero); for baseline step responses, not for GPI.
``circle``    horizontal circle; ``helix`` the same climbing at ``climb_m_s``.
``figure8``   a Lissajous figure eight (1:2) in the horizontal plane.
``waypoints`` rest-to-rest degree-9 polynomial segments through waypoints: every
              derivative up to the 4th is zero at each waypoint, so the pieces join C⁴
              (C⁹ in fact). Pass-through minimum-snap is MISSION's ``mission.trajectory``.
``sequence``  ``segments: [spec, …]`` played one after the other (each but the last needs a
              finite duration); the joins are checked: position, its derivatives to snap and
              yaw must agree, so a sequence is as smooth as its pieces (e.g. a waypoint climb
              from the ground into a ramped helix: a take-off into the helix).

Yaw (``yaw:``) is a number in radians (fixed) or ``heading``: ψ = atan2(v_E, v_N) with ψ̇ and
ψ̈ from the velocity, acceleration and jerk, exactly:
ψ̇ = (v_N a_E − v_E a_N)/h², ψ̈ = ((v_N j_E − v_E j_N) h² − (v_N a_E − v_E a_N)·2(v_N a_N + v_E a_E))/h⁴
with h² = v_N² + v_E². Below a small horizontal speed the heading is held (rate zero).

``circle``, ``helix`` and ``figure8`` take ``ramp_s``: the phase rate and the climb rate rise from zero
to their nominal values along a C⁴ (degree-9) smoothstep, so the reference starts at rest
(take-off into a helix). Every kind takes ``delay_s``: hold the starting sample that long.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass, field

from firmware_sim.schema import SchemaError, from_mapping
from mission.reference import FlatReference, Trajectory, Vec3

_HEADING_MIN_SPEED_M_S = 1e-3


# ---------------------------------------------------------------------------------------
# small scalar helpers


def _smoothstep9(tau: float) -> tuple[float, float, float, float, float]:
    """s(τ) = 126τ⁵ − 420τ⁶ + 540τ⁷ − 315τ⁸ + 70τ⁹ and its four derivatives (in τ).

    s(0)=0, s(1)=1, derivatives 1..4 zero at both ends: rest-to-rest, C⁴ at the joins.
    """
    if tau <= 0.0:
        return (0.0, 0.0, 0.0, 0.0, 0.0)
    if tau >= 1.0:
        return (1.0, 0.0, 0.0, 0.0, 0.0)
    t = tau
    s = t**5 * (126.0 + t * (-420.0 + t * (540.0 + t * (-315.0 + 70.0 * t))))
    d1 = t**4 * (630.0 + t * (-2520.0 + t * (3780.0 + t * (-2520.0 + 630.0 * t))))
    d2 = t**3 * (2520.0 + t * (-12600.0 + t * (22680.0 + t * (-17640.0 + 5040.0 * t))))
    d3 = t**2 * (7560.0 + t * (-50400.0 + t * (113400.0 + t * (-105840.0 + 35280.0 * t))))
    d4 = t * (15120.0 + t * (-151200.0 + t * (453600.0 + t * (-529200.0 + 211680.0 * t))))
    return (s, d1, d2, d3, d4)


# ∫₀¹ s(τ) dτ for the smoothstep above (=1/2 by its symmetry s(τ) + s(1−τ) = 1).
_SMOOTHSTEP9_INTEGRAL = 0.5
# max_τ s'(τ) = s'(1/2) = 630/256
_SMOOTHSTEP9_PEAK_RATE = 630.0 / 256.0


def _ramp_phase(t_s: float, rate: float, ramp_s: float) -> tuple[float, float, float, float, float]:
    """Phase φ(t) = ∫ rate·s(t/T) and its four derivatives; plain rate·t without a ramp."""
    if ramp_s <= 0.0 or t_s >= ramp_s:
        base = rate * (t_s - ramp_s * _SMOOTHSTEP9_INTEGRAL) if ramp_s > 0.0 else rate * t_s
        return (base, rate, 0.0, 0.0, 0.0)
    if t_s <= 0.0:
        return (0.0, 0.0, 0.0, 0.0, 0.0)
    tau = t_s / ramp_s
    # ∫₀^τ s = polynomial of degree 10 (antiderivative of s, times T)
    t = tau
    integ = t**6 * (21.0 + t * (-60.0 + t * (67.5 + t * (-35.0 + 7.0 * t))))
    s, d1, d2, d3, _ = _smoothstep9(tau)
    inv = 1.0 / ramp_s
    return (rate * ramp_s * integ, rate * s, rate * d1 * inv, rate * d2 * inv * inv, rate * d3 * inv**3)


def heading_from_motion(vel: Vec3, acc: Vec3, jerk: Vec3, fallback_rad: float) -> tuple[float, float, float]:
    """Yaw following the horizontal velocity, with exact ψ̇ and ψ̈ (see module docstring)."""
    vn, ve = vel[0], vel[1]
    h2 = vn * vn + ve * ve
    if h2 < _HEADING_MIN_SPEED_M_S**2:
        return (fallback_rad, 0.0, 0.0)
    an, ae = acc[0], acc[1]
    jn, je = jerk[0], jerk[1]
    num = vn * ae - ve * an
    dnum = vn * je - ve * jn
    dh2 = 2.0 * (vn * an + ve * ae)
    return (math.atan2(ve, vn), num / h2, (dnum * h2 - num * dh2) / (h2 * h2))


def _with_yaw(pos: Vec3, vel: Vec3, acc: Vec3, jerk: Vec3, snap: Vec3, yaw: float | None, fallback: float) -> FlatReference:
    if yaw is None:
        psi, dpsi, ddpsi = heading_from_motion(vel, acc, jerk, fallback)
    else:
        psi, dpsi, ddpsi = yaw, 0.0, 0.0
    return FlatReference(
        pos_ned_m=pos, vel_ned_m_s=vel, acc_ned_m_s2=acc, jerk_ned_m_s3=jerk, snap_ned_m_s4=snap,
        yaw_rad=psi, yaw_rate_rad_s=dpsi, yaw_acc_rad_s2=ddpsi,
    )


# ---------------------------------------------------------------------------------------
# trajectories


@dataclass(frozen=True, slots=True, kw_only=True)
class Hover:
    """Hold a point and a heading for ever."""

    pos_ned_m: Vec3
    yaw_rad: float = 0.0
    # The reference never changes: built once, handed out at every sample (the setpoint
    # source asks 600 times a simulated second).
    _ref: FlatReference = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        object.__setattr__(self, "_ref", FlatReference(pos_ned_m=self.pos_ned_m, yaw_rad=self.yaw_rad))

    @property
    def duration_s(self) -> float:
        return math.inf

    def sample(self, t_s: float) -> FlatReference:
        return self._ref


@dataclass(frozen=True, slots=True, kw_only=True)
class Step:
    """Hold ``start_ned_m`` until ``t_step_s``, then ``target_ned_m`` (a jumping setpoint)."""

    start_ned_m: Vec3
    target_ned_m: Vec3
    t_step_s: float = 1.0
    yaw_rad: float = 0.0

    @property
    def duration_s(self) -> float:
        return math.inf

    def sample(self, t_s: float) -> FlatReference:
        pos = self.start_ned_m if t_s < self.t_step_s else self.target_ned_m
        return FlatReference(pos_ned_m=pos, yaw_rad=self.yaw_rad)


@dataclass(frozen=True, slots=True, kw_only=True)
class Helix:
    """Circle of ``radius_m`` about ``center_ned_m`` at phase rate ``omega_rad_s`` (> 0:
    clockwise seen from above, i.e. north → east), climbing at ``climb_m_s`` (0: a circle).

    Position: p = c + r(cos φ, sin φ, 0) + (0, 0, −h), φ = φ₀ + ∫ω, h = ∫climb, both ramped
    together over ``ramp_s`` (see module docstring). ``yaw_rad`` None follows the heading.
    """

    center_ned_m: Vec3
    radius_m: float
    omega_rad_s: float
    climb_m_s: float = 0.0
    phase0_rad: float = 0.0
    ramp_s: float = 0.0
    yaw_rad: float | None = None
    duration: float = math.inf

    @property
    def duration_s(self) -> float:
        return self.duration

    def sample(self, t_s: float) -> FlatReference:
        ph, w1, w2, w3, w4 = _ramp_phase(t_s, self.omega_rad_s, self.ramp_s)
        h, h1, h2, h3, h4 = _ramp_phase(t_s, self.climb_m_s, self.ramp_s)
        phi = self.phase0_rad + ph
        c, s, r = math.cos(phi), math.sin(phi), self.radius_m
        # derivatives of (cos φ, sin φ) by the chain rule (Faà di Bruno up to order 4)
        # d/dt cos φ = −s φ', d²: −c φ'² − s φ'', d³: s φ'³ − 3c φ'φ'' − s φ''',
        # d⁴: c φ'⁴ + 6 s φ'²φ'' − 3c φ''² − 4c φ'φ''' − s φ''''
        c1, s1 = -s * w1, c * w1
        c2 = -c * w1 * w1 - s * w2
        s2 = -s * w1 * w1 + c * w2
        c3 = s * w1**3 - 3.0 * c * w1 * w2 - s * w3
        s3 = -c * w1**3 - 3.0 * s * w1 * w2 + c * w3
        c4 = c * w1**4 + 6.0 * s * w1 * w1 * w2 - 3.0 * c * w2 * w2 - 4.0 * c * w1 * w3 - s * w4
        s4 = s * w1**4 - 6.0 * c * w1 * w1 * w2 - 3.0 * s * w2 * w2 - 4.0 * s * w1 * w3 + c * w4
        cx, cy, cz = self.center_ned_m
        return _with_yaw(
            (cx + r * c, cy + r * s, cz - h),
            (r * c1, r * s1, -h1),
            (r * c2, r * s2, -h2),
            (r * c3, r * s3, -h3),
            (r * c4, r * s4, -h4),
            self.yaw_rad,
            phi + (math.pi / 2 if self.omega_rad_s >= 0.0 else -math.pi / 2),
        )


def Circle(**kw: object) -> Helix:
    """A helix that does not climb."""
    return Helix(climb_m_s=0.0, **kw)  # type: ignore[arg-type]


@dataclass(frozen=True, slots=True, kw_only=True)
class FigureEight:
    """Lissajous figure eight: p = c + (a sin φ, (b/2) sin 2φ, 0) with φ = ∫ω — north extent
    ±a, east extent ±b/2; at full rate the horizontal speed never vanishes, so ``yaw:
    heading`` is smooth. ``ramp_s`` ramps φ̇ in from rest as for the helix (a take-off into
    the figure eight); without it the reference starts at full speed."""

    center_ned_m: Vec3
    half_length_m: float  # a
    width_m: float  # b
    omega_rad_s: float
    ramp_s: float = 0.0
    yaw_rad: float | None = None
    duration: float = math.inf

    @property
    def duration_s(self) -> float:
        return self.duration

    def sample(self, t_s: float) -> FlatReference:
        a, b = self.half_length_m, 0.5 * self.width_m
        if self.ramp_s > 0.0:
            w = _ramp_phase(t_s, self.omega_rad_s, self.ramp_s)
        else:  # the closed form at constant rate (bit-for-bit what it was before ramps)
            w = (self.omega_rad_s * t_s, self.omega_rad_s, 0.0, 0.0, 0.0)
        n = _sin_chain(a, 1.0, w)
        e = _sin_chain(b, 2.0, w)
        cx, cy, cz = self.center_ned_m
        z = (0.0, 0.0, 0.0, 0.0)
        return _with_yaw(
            (cx + n[0], cy + e[0], cz),
            (n[1], e[1], z[0]), (n[2], e[2], z[1]), (n[3], e[3], z[2]), (n[4], e[4], z[3]),
            self.yaw_rad,
            math.atan2(self.width_m, self.half_length_m),  # the tangent where it starts, at rest
        )


def _sin_chain(amp: float, k: float, w: tuple[float, float, float, float, float]) -> tuple[float, ...]:
    """amp·sin(kφ(t)) and its four time derivatives (Faà di Bruno), from φ and φ̇ … φ⁗."""
    ph, w1, w2, w3, w4 = w
    s, c = math.sin(k * ph), math.cos(k * ph)
    f1, f2, f3, f4 = amp * k * c, -amp * k * k * s, -amp * k**3 * c, amp * k**4 * s
    if w2 == 0.0 and w3 == 0.0 and w4 == 0.0:  # constant rate: the plain powers
        return (amp * s, f1 * w1, f2 * w1 * w1, f3 * w1**3, f4 * w1**4)
    return (
        amp * s,
        f1 * w1,
        f2 * w1 * w1 + f1 * w2,
        f3 * w1**3 + 3.0 * f2 * w1 * w2 + f1 * w3,
        f4 * w1**4 + 6.0 * f3 * w1 * w1 * w2 + 3.0 * f2 * w2 * w2 + 4.0 * f2 * w1 * w3 + f1 * w4,
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class Waypoints:
    """Rest-to-rest degree-9 segments through ``points_ned_m`` (C⁴ at every join).

    Segment k takes ``segment_s[k]``; yaw is fixed (``yaw_rad``), follows the heading of each
    segment's direction (constant per segment, so only when segments are collinear is that
    smooth — prefer ``yaws_rad``), or blends ``yaws_rad[k]`` → ``yaws_rad[k+1]`` with the same
    smoothstep, taking the short way round.
    """

    points_ned_m: tuple[Vec3, ...]
    segment_s: tuple[float, ...]
    yaw_rad: float = 0.0
    yaws_rad: tuple[float, ...] | None = None

    @property
    def duration_s(self) -> float:
        return sum(self.segment_s)

    def sample(self, t_s: float) -> FlatReference:
        t = max(t_s, 0.0)
        k = 0
        while k < len(self.segment_s) - 1 and t >= self.segment_s[k]:
            t -= self.segment_s[k]
            k += 1
        T = self.segment_s[k]
        tau = min(t / T, 1.0)
        s, d1, d2, d3, d4 = _smoothstep9(tau)
        p0, p1 = self.points_ned_m[k], self.points_ned_m[k + 1]
        dp = (p1[0] - p0[0], p1[1] - p0[1], p1[2] - p0[2])
        sc = (d1 / T, d2 / T**2, d3 / T**3, d4 / T**4)
        pos = (p0[0] + dp[0] * s, p0[1] + dp[1] * s, p0[2] + dp[2] * s)
        der = [tuple(d * c for d in dp) for c in sc]
        if self.yaws_rad is None:
            psi, dpsi, ddpsi = self.yaw_rad, 0.0, 0.0
        else:
            y0 = self.yaws_rad[k]
            dy = (self.yaws_rad[k + 1] - y0 + math.pi) % (2 * math.pi) - math.pi
            psi, dpsi, ddpsi = y0 + dy * s, dy * sc[0], dy * sc[1]
        return FlatReference(
            pos_ned_m=pos, vel_ned_m_s=der[0], acc_ned_m_s2=der[1], jerk_ned_m_s3=der[2],  # type: ignore[arg-type]
            snap_ned_m_s4=der[3], yaw_rad=psi, yaw_rate_rad_s=dpsi, yaw_acc_rad_s2=ddpsi,  # type: ignore[arg-type]
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class Delayed:
    """Hold ``inner.sample(0)`` (at rest, derivatives zeroed) for ``delay_s``, then play it."""

    inner: Trajectory
    delay_s: float

    @property
    def duration_s(self) -> float:
        return self.delay_s + self.inner.duration_s

    def sample(self, t_s: float) -> FlatReference:
        if t_s < self.delay_s:
            r = self.inner.sample(0.0)
            return FlatReference(pos_ned_m=r.pos_ned_m, yaw_rad=r.yaw_rad)
        return self.inner.sample(t_s - self.delay_s)


@dataclass(frozen=True, slots=True, kw_only=True)
class Sequence:
    """Trajectories one after another; ``starts_s[k]`` is when piece k begins."""

    pieces: tuple[Trajectory, ...]
    starts_s: tuple[float, ...]

    @property
    def duration_s(self) -> float:
        return self.starts_s[-1] + self.pieces[-1].duration_s

    def sample(self, t_s: float) -> FlatReference:
        k = len(self.starts_s) - 1
        while k > 0 and t_s < self.starts_s[k]:
            k -= 1
        return self.pieces[k].sample(t_s - self.starts_s[k])


def _join_mismatch(a: FlatReference, b: FlatReference) -> str | None:
    pairs = (("position", a.pos_ned_m, b.pos_ned_m), ("velocity", a.vel_ned_m_s, b.vel_ned_m_s),
             ("acceleration", a.acc_ned_m_s2, b.acc_ned_m_s2), ("jerk", a.jerk_ned_m_s3, b.jerk_ned_m_s3),
             ("snap", a.snap_ned_m_s4, b.snap_ned_m_s4))
    for name, u, v in pairs:
        if max(abs(x - y) for x, y in zip(u, v)) > 1e-6:
            return f"{name} jumps from {tuple(round(x, 6) for x in u)} to {tuple(round(x, 6) for x in v)}"
    dyaw = (a.yaw_rad - b.yaw_rad + math.pi) % (2 * math.pi) - math.pi
    if abs(dyaw) > 1e-6 or abs(a.yaw_rate_rad_s - b.yaw_rate_rad_s) > 1e-6 or abs(a.yaw_acc_rad_s2 - b.yaw_acc_rad_s2) > 1e-6:
        return f"yaw jumps from ({a.yaw_rad:.6g}, {a.yaw_rate_rad_s:.6g}) to ({b.yaw_rad:.6g}, {b.yaw_rate_rad_s:.6g})"
    return None


def _sequence(spec: Mapping[str, object], path: str) -> Sequence:
    unknown = sorted(set(spec) - {"kind", "segments"})
    if unknown:
        raise SchemaError(f"{path}.{unknown[0]}", "unknown key (allowed: kind, segments)")
    segs = spec.get("segments")
    if not isinstance(segs, (list, tuple)) or len(segs) == 0:
        raise SchemaError(f"{path}.segments", "must be a non-empty list of reference specs")
    pieces: list[Trajectory] = []
    starts: list[float] = []
    t = 0.0
    for i, seg in enumerate(segs):
        sub = f"{path}.segments[{i}]"
        if isinstance(seg, Mapping) and seg.get("kind") == "sequence":
            raise SchemaError(f"{sub}.kind", "a sequence cannot nest another sequence")
        piece = trajectory_from_spec(seg, sub)
        if pieces:
            prev = pieces[-1]
            if not math.isfinite(prev.duration_s):
                raise SchemaError(f"{path}.segments[{i - 1}]", "never ends (give it a duration_s) but is not the last segment")
            why = _join_mismatch(prev.sample(prev.duration_s), piece.sample(0.0))
            if why is not None:
                raise SchemaError(sub, f"does not join the previous segment smoothly: {why}")
        pieces.append(piece)
        starts.append(t)
        t += piece.duration_s
    return Sequence(pieces=tuple(pieces), starts_s=tuple(starts))


# ---------------------------------------------------------------------------------------
# scenario specs → trajectories


class Kind(enum.Enum):
    HOVER = "hover"
    STEP = "step"
    CIRCLE = "circle"
    HELIX = "helix"
    FIGURE8 = "figure8"
    WAYPOINTS = "waypoints"
    SEQUENCE = "sequence"


def _positive(name: str, v: float) -> None:
    if not v > 0.0:
        raise ValueError(f"{name} must be > 0, got {v}")


@dataclass(frozen=True, slots=True, kw_only=True)
class _HoverSpec:
    kind: str
    pos_ned_m: Vec3
    yaw_rad: float = 0.0
    delay_s: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class _StepSpec:
    kind: str
    start_ned_m: Vec3
    target_ned_m: Vec3
    t_step_s: float = 1.0
    yaw_rad: float = 0.0
    delay_s: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class _HelixSpec:
    kind: str
    center_ned_m: Vec3
    radius_m: float
    omega_rad_s: float
    climb_m_s: float = 0.0
    phase0_rad: float = 0.0
    ramp_s: float = 0.0
    yaw: float | str = "heading"
    duration_s: float | None = None
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        _positive("radius_m", self.radius_m)
        if self.omega_rad_s == 0.0:
            raise ValueError("omega_rad_s must not be 0")
        if self.ramp_s < 0.0:
            raise ValueError("ramp_s must be ≥ 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class _Figure8Spec:
    kind: str
    center_ned_m: Vec3
    half_length_m: float
    width_m: float
    omega_rad_s: float
    ramp_s: float = 0.0
    yaw: float | str = "heading"
    duration_s: float | None = None
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        if self.ramp_s < 0.0:
            raise ValueError("ramp_s must be ≥ 0")
        _positive("half_length_m", self.half_length_m)
        _positive("width_m", self.width_m)
        _positive("omega_rad_s", self.omega_rad_s)


@dataclass(frozen=True, slots=True, kw_only=True)
class _WaypointsSpec:
    kind: str
    points_ned_m: tuple[Vec3, ...]
    speed_m_s: float | None = None  # segment time = peak-speed-limited rest-to-rest
    segment_s: tuple[float, ...] | None = None
    yaw_rad: float = 0.0
    yaws_rad: tuple[float, ...] | None = None
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        n = len(self.points_ned_m)
        if n < 2:
            raise ValueError("points_ned_m needs at least 2 points")
        if (self.speed_m_s is None) == (self.segment_s is None):
            raise ValueError("give exactly one of speed_m_s and segment_s")
        if self.speed_m_s is not None:
            _positive("speed_m_s", self.speed_m_s)
        if self.segment_s is not None:
            if len(self.segment_s) != n - 1:
                raise ValueError(f"segment_s needs {n - 1} durations, got {len(self.segment_s)}")
            for d in self.segment_s:
                _positive("segment_s", d)
        if self.yaws_rad is not None and len(self.yaws_rad) != n:
            raise ValueError(f"yaws_rad needs {n} angles, got {len(self.yaws_rad)}")


def _yaw_option(value: float | str, path: str) -> float | None:
    if isinstance(value, str):
        if value != "heading":
            raise SchemaError(f"{path}.yaw", f"must be a number (rad) or 'heading', got {value!r}")
        return None
    return float(value)


def trajectory_from_spec(spec: Mapping[str, object], path: str = "reference") -> Trajectory:
    """Build a trajectory from a scenario's ``reference:`` mapping; errors name the key path."""
    if not isinstance(spec, Mapping):
        raise SchemaError(path, f"must be a mapping, got {type(spec).__name__}")
    if "kind" not in spec:
        raise SchemaError(f"{path}.kind", "is required")
    try:
        kind = Kind(spec["kind"])
    except ValueError:
        allowed = ", ".join(repr(k.value) for k in Kind)
        raise SchemaError(f"{path}.kind", f"must be one of {allowed}, got {spec['kind']!r}") from None
    traj: Trajectory
    if kind is Kind.SEQUENCE:
        return _sequence(spec, path)
    if kind is Kind.HOVER:
        h = from_mapping(_HoverSpec, spec, path)
        traj, delay = Hover(pos_ned_m=h.pos_ned_m, yaw_rad=h.yaw_rad), h.delay_s
    elif kind is Kind.STEP:
        st = from_mapping(_StepSpec, spec, path)
        traj = Step(start_ned_m=st.start_ned_m, target_ned_m=st.target_ned_m, t_step_s=st.t_step_s, yaw_rad=st.yaw_rad)
        delay = st.delay_s
    elif kind in (Kind.CIRCLE, Kind.HELIX):
        hx = from_mapping(_HelixSpec, spec, path)
        if kind is Kind.CIRCLE and hx.climb_m_s != 0.0:
            raise SchemaError(f"{path}.climb_m_s", "a circle does not climb (use kind: helix)")
        traj = Helix(
            center_ned_m=hx.center_ned_m, radius_m=hx.radius_m, omega_rad_s=hx.omega_rad_s,
            climb_m_s=hx.climb_m_s, phase0_rad=hx.phase0_rad, ramp_s=hx.ramp_s,
            yaw_rad=_yaw_option(hx.yaw, path), duration=math.inf if hx.duration_s is None else hx.duration_s,
        )
        delay = hx.delay_s
    elif kind is Kind.FIGURE8:
        f8 = from_mapping(_Figure8Spec, spec, path)
        traj = FigureEight(
            center_ned_m=f8.center_ned_m, half_length_m=f8.half_length_m, width_m=f8.width_m,
            omega_rad_s=f8.omega_rad_s, ramp_s=f8.ramp_s, yaw_rad=_yaw_option(f8.yaw, path),
            duration=math.inf if f8.duration_s is None else f8.duration_s,
        )
        delay = f8.delay_s
    else:
        wp = from_mapping(_WaypointsSpec, spec, path)
        if wp.segment_s is not None:
            seg = wp.segment_s
        else:
            assert wp.speed_m_s is not None
            seg = tuple(
                max(_SMOOTHSTEP9_PEAK_RATE * math.dist(a, b) / wp.speed_m_s, 1e-3)
                for a, b in zip(wp.points_ned_m[:-1], wp.points_ned_m[1:])
            )
        traj = Waypoints(points_ned_m=wp.points_ned_m, segment_s=seg, yaw_rad=wp.yaw_rad, yaws_rad=wp.yaws_rad)
        delay = wp.delay_s
    if delay < 0.0:
        raise SchemaError(f"{path}.delay_s", "must be ≥ 0")
    return Delayed(inner=traj, delay_s=delay) if delay > 0.0 else traj
