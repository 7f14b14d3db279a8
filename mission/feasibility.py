"""Feasibility of references through differential flatness, and the repair by slowing down.

From the flat outputs (NED position derivatives and yaw) of a quadrotor of mass m:

- thrust vector  f = m (g e_z − a)  (NED, e_z down; the rotors push along −b₃, so
  b₃ = −f/|f| points down the body and the collective thrust is T = |f|);
- tilt  θ = acos(b₃ · e_z) = acos((g − a_z)/|g e_z − a|);
- body rates: ḃ₃ = −(j − (j·b₃) b₃)/|f|·m gives the roll/pitch rate magnitude
  |ω_xy| = |ḃ₃| (Mellinger & Kumar 2011, eq. 7's h_ω), and r ≈ ψ̇ (b₃ · e_z).

Slowing a trajectory by α (``TimeScaled``) divides velocity by α, acceleration by α², jerk
by α³, so thrust and tilt tend to their hover values and rates to zero; the smallest α that
meets every limit is found by bisection on the samples (which scale exactly, so the
trajectory is sampled once). A reference that needs more than thrust at hover, or a slower
speed than ``min_scale`` allows, is refused.

For paths flown at speed v, the acceleration normal to the path is v² κ; the tilt it needs
is atan(v² κ / g) for a horizontal turn, so v_max = sqrt(g tan θ_max / κ_max).

Limits are plain numbers (``mission`` cannot import the vehicle model); guidance fills them
from ``quadsitl.control.model.VehicleModel``.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field


@dataclass(frozen=True, slots=True, kw_only=True)
class Limits:
    mass_kg: float
    gravity_m_s2: float = 9.81
    max_thrust_n: float  # collective
    min_thrust_n: float = 0.0
    max_tilt_rad: float = math.radians(35.0)
    max_rate_rad_s: float = math.radians(220.0)  # roll/pitch
    max_yaw_rate_rad_s: float = math.radians(120.0)
    margin: float = 0.8  # use this fraction of thrust above hover, of the tilt and of the rates

    def __post_init__(self) -> None:
        for name in ("mass_kg", "gravity_m_s2", "max_thrust_n", "max_tilt_rad", "max_rate_rad_s", "max_yaw_rate_rad_s"):
            v = getattr(self, name)
            if not (math.isfinite(v) and v > 0.0):
                raise ValueError(f"{name} must be > 0, got {v}")
        if not 0.0 < self.margin <= 1.0:
            raise ValueError(f"margin must be in (0, 1], got {self.margin}")

    @property
    def hover_thrust_n(self) -> float:
        return self.mass_kg * self.gravity_m_s2

    @property
    def usable_thrust_n(self) -> float:
        """Thrust the planner may ask for: hover plus ``margin`` of the headroom."""
        hover = self.hover_thrust_n
        return hover + self.margin * (self.max_thrust_n - hover)

    @property
    def usable_tilt_rad(self) -> float:
        return self.margin * self.max_tilt_rad


@dataclass(frozen=True, slots=True, kw_only=True)
class Peaks:
    speed_m_s: float = 0.0
    acc_m_s2: float = 0.0
    thrust_max_n: float = 0.0
    thrust_min_n: float = math.inf
    tilt_rad: float = 0.0
    rate_rad_s: float = 0.0
    yaw_rate_rad_s: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class Verdict:
    """Result of checking one reference: fly as is, fly slowed by ``time_scale``, or refuse."""

    feasible: bool
    time_scale: float = 1.0
    peaks: Peaks = field(default_factory=Peaks)  # after the time scaling
    reason: str | None = None  # why it was slowed or refused


def flat_quantities(acc, jerk, yaw_rate: float, mass_kg: float, g: float) -> tuple[float, float, float, float]:
    """(thrust N, tilt rad, roll/pitch rate rad/s, yaw body rate rad/s) from flat outputs."""
    fx, fy, fz = -acc[0], -acc[1], g - acc[2]  # f/m = g e_z − a
    n = math.sqrt(fx * fx + fy * fy + fz * fz)
    if n < 1e-9:
        return 0.0, math.pi, math.inf, yaw_rate
    b3 = (-fx / n, -fy / n, -fz / n)  # body down axis
    cos_tilt = -b3[2]
    # ḃ₃ = −(ḟ − (ḟ·u)u)/|f| with ḟ/m = −j and u = f/|f| = −b₃
    jx, jy, jz = jerk
    jb = jx * b3[0] + jy * b3[1] + jz * b3[2]
    wx, wy, wz = jx - jb * b3[0], jy - jb * b3[1], jz - jb * b3[2]
    rate = math.sqrt(wx * wx + wy * wy + wz * wz) / n
    return mass_kg * n, math.acos(max(-1.0, min(1.0, cos_tilt))), rate, yaw_rate * cos_tilt


class _Samples:
    """Samples of a trajectory at unit time scale, re-evaluated cheaply for any α."""

    def __init__(self, traj, dt_s: float) -> None:
        duration = traj.duration_s
        if not math.isfinite(duration):
            raise ValueError("cannot check a trajectory of infinite duration")
        n = max(int(math.ceil(duration / dt_s)), 64)  # at least 64 samples on short moves
        self.rows = []
        for k in range(n + 1):
            r = traj.sample(duration * k / n)
            self.rows.append((r.vel_ned_m_s, r.acc_ned_m_s2, r.jerk_ned_m_s3, r.yaw_rate_rad_s))

    def peaks(self, alpha: float, lim: Limits) -> Peaks:
        k1 = 1.0 / alpha
        k2, k3 = k1 * k1, k1 * k1 * k1
        sp = ac = tmax = tilt = rate = yr = 0.0
        tmin = math.inf
        for v, a, j, w in self.rows:
            aa = (a[0] * k2, a[1] * k2, a[2] * k2)
            t, th, r, y = flat_quantities(aa, (j[0] * k3, j[1] * k3, j[2] * k3), w * k1, lim.mass_kg, lim.gravity_m_s2)
            sp = max(sp, math.sqrt(v[0] ** 2 + v[1] ** 2 + v[2] ** 2) * k1)
            ac = max(ac, math.sqrt(aa[0] ** 2 + aa[1] ** 2 + aa[2] ** 2))
            tmax, tmin, tilt, rate, yr = max(tmax, t), min(tmin, t), max(tilt, th), max(rate, r), max(yr, abs(y))
        return Peaks(speed_m_s=sp, acc_m_s2=ac, thrust_max_n=tmax, thrust_min_n=tmin, tilt_rad=tilt,
                     rate_rad_s=rate, yaw_rate_rad_s=yr)


def violation(p: Peaks, lim: Limits) -> str | None:
    """The first limit ``p`` breaks, in words, or None."""
    m = lim.margin
    if p.thrust_max_n > lim.usable_thrust_n:
        return f"thrust {p.thrust_max_n:.2f} N > {lim.usable_thrust_n:.2f} N usable"
    if p.thrust_min_n < lim.min_thrust_n + (1.0 - m) * (lim.hover_thrust_n - lim.min_thrust_n):
        return f"thrust {p.thrust_min_n:.2f} N too low (free fall)"
    if p.tilt_rad > lim.usable_tilt_rad:
        return f"tilt {math.degrees(p.tilt_rad):.1f}° > {math.degrees(lim.usable_tilt_rad):.1f}°"
    if p.rate_rad_s > m * lim.max_rate_rad_s:
        return f"roll/pitch rate {math.degrees(p.rate_rad_s):.0f}°/s > {math.degrees(m * lim.max_rate_rad_s):.0f}°/s"
    if p.yaw_rate_rad_s > m * lim.max_yaw_rate_rad_s:
        return f"yaw rate {math.degrees(p.yaw_rate_rad_s):.0f}°/s > {math.degrees(m * lim.max_yaw_rate_rad_s):.0f}°/s"
    return None


def check_trajectory(traj, lim: Limits, *, dt_s: float = 0.04, max_scale: float = 20.0) -> Verdict:
    """Check ``traj`` against ``lim``; if infeasible, find the least time scale α ≥ 1 that fixes it."""
    if lim.hover_thrust_n >= lim.usable_thrust_n or lim.max_thrust_n <= lim.hover_thrust_n:
        return Verdict(feasible=False, reason=f"the vehicle cannot hover: weight {lim.hover_thrust_n:.2f} N ≥ max thrust {lim.max_thrust_n:.2f} N")
    samples = _Samples(traj, dt_s)
    p1 = samples.peaks(1.0, lim)
    why = violation(p1, lim)
    if why is None:
        return Verdict(feasible=True, peaks=p1)
    p_max = samples.peaks(max_scale, lim)
    if violation(p_max, lim) is not None:
        return Verdict(feasible=False, peaks=p1, reason=f"{why}, even {max_scale:g}× slower")
    lo, hi = 1.0, max_scale
    while hi - lo > 1e-3 * hi:
        mid = 0.5 * (lo + hi)
        if violation(samples.peaks(mid, lim), lim) is None:
            hi = mid
        else:
            lo = mid
    return Verdict(feasible=True, time_scale=hi, peaks=samples.peaks(hi, lim), reason=why)


def max_path_speed(curvature_max_per_m: float, lim: Limits) -> float:
    """Highest along-path speed with v²κ within the tilt limit (horizontal turn)."""
    if curvature_max_per_m <= 0.0:
        return math.inf
    return math.sqrt(lim.gravity_m_s2 * math.tan(lim.usable_tilt_rad) / curvature_max_per_m)


def curve_curvature_max(curve, n: int = 2000) -> tuple[float, float]:
    """(max curvature 1/m, length m) of a ``mission.paths`` curve by sampling its derivatives."""
    lo, hi = curve.param_range
    if not (math.isfinite(lo) and math.isfinite(hi)):
        raise ValueError("curve has an unbounded parameter range")
    kmax = 0.0
    for k in range(n + 1):
        lam = lo + (hi - lo) * k / n
        d = curve.derivs(lam, 2)
        d1, d2 = d[1], d[2]
        cx = d1[1] * d2[2] - d1[2] * d2[1]
        cy = d1[2] * d2[0] - d1[0] * d2[2]
        cz = d1[0] * d2[1] - d1[1] * d2[0]
        s1 = math.sqrt(d1[0] ** 2 + d1[1] ** 2 + d1[2] ** 2)
        kmax = max(kmax, math.sqrt(cx * cx + cy * cy + cz * cz) / s1**3)
    return kmax, curve.length_m
