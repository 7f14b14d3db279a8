"""Analytic trajectories: closed-form flat outputs with exact derivatives.

Each class implements ``mission.flat_reference.Trajectory``. Positions are NED metres relative
to home (so an altitude of 2 m is z = −2). Every trajectory gives position with its exact
derivatives up to snap and yaw with its first two derivatives, in closed form (no finite
differences), because GPI feeds the snap forward (GPI paper, eq. 36–39).

Classes: ``Hover``, ``Step``, ``Helix`` (and ``Circle``), ``FigureEight``, ``Waypoints``,
``Delayed``, ``Sequence``; built from a scenario's ``reference:`` mapping by
``mission.trajectory_specs.trajectory_from_spec``, whose docstring lists the kinds.

Yaw (``yaw:``) is a number in radians (fixed) or ``heading``: ψ = atan2(v_E, v_N) with ψ̇ and
ψ̈ from the velocity, acceleration and jerk, exactly:
ψ̇ = (v_N a_E − v_E a_N)/h², ψ̈ = ((v_N j_E − v_E j_N) h² − (v_N a_E − v_E a_N)·2(v_N a_N + v_E a_E))/h⁴
with h² = v_N² + v_E². Below a small horizontal speed the heading is held (rate zero).

``circle``, ``helix`` and ``figure8`` take ``ramp_s``: the phase rate and the climb rate rise from zero
to their nominal values along a C⁴ (degree-9) smoothstep, so the reference starts at rest
(take-off into a helix). Every kind takes ``delay_s``: hold the starting sample that long.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

from mission.flat_reference import FlatReference, Trajectory, Vec3, flat_reference
from mission.primitives import ramp_phase, smoothstep9

_HEADING_MIN_SPEED_M_S = 1e-3
_HEADING_MIN_SPEED2 = _HEADING_MIN_SPEED_M_S**2  # (a constant here, so kernels compare the same)


# ---------------------------------------------------------------------------------------
# small scalar helpers


def heading_from_motion(vel: Vec3, acc: Vec3, jerk: Vec3, fallback_rad: float) -> tuple[float, float, float]:
    """Yaw following the horizontal velocity, with exact ψ̇ and ψ̈ (see module docstring)."""
    vn, ve = vel[0], vel[1]
    h2 = vn * vn + ve * ve
    if h2 < _HEADING_MIN_SPEED2:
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
    return flat_reference(pos, vel, acc, jerk, snap, psi, dpsi, ddpsi)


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

    # helix_flat's arguments after t_s, as floats (built once; the setpoint source samples
    # 600 times a simulated second)
    _args: tuple = field(init=False, repr=False, compare=False)

    def __post_init__(self) -> None:
        cx, cy, cz = self.center_ned_m
        heading = self.yaw_rad is None
        object.__setattr__(self, "_args", (
            float(cx), float(cy), float(cz), float(self.radius_m), float(self.omega_rad_s),
            float(self.climb_m_s), float(self.phase0_rad), float(self.ramp_s), heading,
            0.0 if heading else float(self.yaw_rad)))  # type: ignore[arg-type]

    def sample(self, t_s: float) -> FlatReference:
        f = Kernels.helix(float(t_s), *self._args)
        return flat_reference((f[0], f[1], f[2]), (f[3], f[4], f[5]), (f[6], f[7], f[8]),
                              (f[9], f[10], f[11]), (f[12], f[13], f[14]), f[15], f[16], f[17])


def helix_flat(t_s: float, cx: float, cy: float, cz: float, r: float, omega: float,
               climb: float, phase0: float, ramp_s: float, heading: bool,
               yaw_rad: float) -> tuple[float, ...]:
    """``Helix.sample`` as 18 floats (position, velocity, acceleration, jerk, snap, then ψ,
    ψ̇, ψ̈): a kernel of floats, compiled at set-up by ``quadsitl.control.trajectory_kernels``
    (into ``Kernels``); this readable form is the reference. ``heading``: the yaw follows
    the heading (``yaw_rad`` unused)."""
    ph, w1, w2, w3, w4 = ramp_phase(t_s, omega, ramp_s)
    h, h1, h2, h3, h4 = ramp_phase(t_s, climb, ramp_s)
    phi = phase0 + ph
    c, s = math.cos(phi), math.sin(phi)
    # derivatives of (cos φ, sin φ) by the chain rule (Faà di Bruno up to order 4)
    # d/dt cos φ = −s φ', d²: −c φ'² − s φ'', d³: s φ'³ − 3c φ'φ'' − s φ''',
    # d⁴: c φ'⁴ + 6 s φ'²φ'' − 3c φ''² − 4c φ'φ''' − s φ''''
    # (float exponents: libm's pow both in Python and compiled, so the same bits)
    w1_3, w1_4 = w1**3.0, w1**4.0
    c1, s1 = -s * w1, c * w1
    c2 = -c * w1 * w1 - s * w2
    s2 = -s * w1 * w1 + c * w2
    c3 = s * w1_3 - 3.0 * c * w1 * w2 - s * w3
    s3 = -c * w1_3 - 3.0 * s * w1 * w2 + c * w3
    c4 = c * w1_4 + 6.0 * s * w1 * w1 * w2 - 3.0 * c * w2 * w2 - 4.0 * c * w1 * w3 - s * w4
    s4 = s * w1_4 - 6.0 * c * w1 * w1 * w2 - 3.0 * s * w2 * w2 - 4.0 * s * w1 * w3 + c * w4
    vel, acc, jerk = (r * c1, r * s1, -h1), (r * c2, r * s2, -h2), (r * c3, r * s3, -h3)
    if heading:
        fallback = phi + (math.pi / 2 if omega >= 0.0 else -math.pi / 2)
        psi, dpsi, ddpsi = heading_from_motion(vel, acc, jerk, fallback)
    else:
        psi, dpsi, ddpsi = yaw_rad, 0.0, 0.0
    return (cx + r * c, cy + r * s, cz - h, vel[0], vel[1], vel[2], acc[0], acc[1], acc[2],
            jerk[0], jerk[1], jerk[2], r * c4, r * s4, -h4, psi, dpsi, ddpsi)


class Kernels:
    """The trajectory kernels in use: the Python ones here, or the compiled ones that
    ``quadsitl.control.trajectory_kernels.install`` puts here at set-up (``mission``
    compiles nothing itself)."""

    helix = staticmethod(helix_flat)

    @classmethod
    def use(cls, helix) -> None:
        cls.helix = staticmethod(helix)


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
            w = ramp_phase(t_s, self.omega_rad_s, self.ramp_s)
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
        s, d1, d2, d3, d4 = smoothstep9(tau)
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
        return flat_reference(pos, der[0], der[1], der[2], der[3], psi, dpsi, ddpsi)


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
