"""The GPI controller's reference governor (not in the paper; ``GpiConfig.governor_*``).

The GPI tracks y* + δ instead of y*. δ starts at the vehicle's offset from the reference
(position and velocity, acceleration and jerk) and decays along two C⁴ fourth-order
responses, δ⁽⁴⁾ = −(4ωδ⃛ + 6ω²δ̈ + 4ω³δ̇ + ω⁴δ): position and velocity at ``governor_rad_s``,
acceleration and jerk at the faster ``governor_fast_rad_s`` (they are the previous
controller's momentary attitude motion). So the compensators only ever see small errors:
a 7th-order loop tuned for tracking commands snap ∝ k₃·e (k₃ ≈ 10⁵ at 6 rad/s), and a metre
of error asks for far more than the thrust and tilt limits give. Near the reference δ is
zero and the controller is exactly the paper's.

It is anchored at engagement, when the position error exceeds ``reanchor_error_m``, and at a
step in y*'s velocity or acceleration (``jump_anchor``: a velocity-step entry, a waypoint
corner), and shifted when the position feedback changes source (``stale_fix_s``). Plain
floats: this runs every control tick.
"""

from __future__ import annotations

import functools
import math
from dataclasses import dataclass

import numpy as np

from mission.flat_reference import FlatReference
from quadsitl.control.gpi.config import Derivatives, GpiConfig
from quadsitl.control.model import VehicleModel

Vec3 = tuple[float, float, float]


@functools.cache  # pure; a controller's set-up asks for the same rates again
def governor_transition(omega_rad_s: float, dt_s: float) -> tuple[tuple[float, ...], ...]:
    """Φ = exp(A T) of the governor's δ⁽⁴⁾ = −(s + ω)⁴-companion dynamics, states (δ, δ̇, δ̈, δ⃛)."""
    from scipy.linalg import expm

    w = omega_rad_s
    a = np.zeros((4, 4))
    a[0, 1] = a[1, 2] = a[2, 3] = 1.0
    a[3] = (-(w**4), -4.0 * w**3, -6.0 * w**2, -4.0 * w)
    return tuple(tuple(float(v) for v in row) for row in expm(a * dt_s))


@functools.cache
def unit_peaks() -> tuple[float, float, float, float]:
    """Peak |δ̈| and |δ⃛| of the (s + 1)⁴ response from a unit position offset (1, 0, 0, 0)
    and from a unit velocity offset (0, 1, 0, 0): (acc_p, acc_v, jerk_p, jerk_v). At rate ω
    they scale as acc ω², acc_v ω, jerk_p ω³, jerk_v ω² (time scaled by 1/ω)."""
    from scipy.linalg import expm

    a = np.zeros((4, 4))
    a[0, 1] = a[1, 2] = a[2, 3] = 1.0
    a[3] = (-1.0, -4.0, -6.0, -4.0)
    step = expm(a * 0.01)
    out = []
    for x0 in ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0)):
        x, peak_a, peak_j = np.array(x0), 0.0, 0.0
        for _ in range(2000):  # 20 time constants
            peak_a, peak_j = max(peak_a, abs(x[2])), max(peak_j, abs(x[3]))
            x = step @ x
        out.append((peak_a, peak_j))
    return out[0][0], out[1][0], out[0][1], out[1][1]


def tilt_acc_authority_rad_s2(model: VehicleModel) -> float:
    """The roll or pitch acceleration (rad/s², the smaller) the rotors give from a hover: each
    rotor moved from m·g/n by its margin to the nearer thrust limit, the two sides opposed."""
    hover_n = model.mass_kg * model.gravity_m_s2 / len(model.rotors)
    margins = [(r, min(r.max_thrust_n - hover_n, hover_n - r.min_thrust_n)) for r in model.rotors]
    roll = sum(abs(r.pos_frd_m[1]) * m for r, m in margins) / model.inertia_kg_m2[0][0]
    pitch = sum(abs(r.pos_frd_m[0]) * m for r, m in margins) / model.inertia_kg_m2[1][1]
    return max(0.0, min(roll, pitch))


@dataclass(frozen=True, slots=True)
class AdaptiveRate:
    """``GpiConfig.governor_max_rad_s`` and its budgets: the slow chain's rate chosen per
    anchor (see ``ReferenceGovernor.anchor``)."""

    max_rad_s: float
    acc_m_s2: float  # the return's peak acceleration may use this (less the reference's own)
    jerk_m_s3: float  # … and this peak jerk (g × the tilt rate it asks for)
    snap_m_s4: float | None = None  # … and this peak snap (g × the tilt acceleration); None: unbounded
    grid_rad_s: float = 0.25  # rates are taken on this grid, rounded down (Φ precomputed)


def adaptive_rate(cfg: GpiConfig, model: VehicleModel, max_tilt_rad: float) -> AdaptiveRate | None:
    """``cfg``'s adaptive return rate and its budgets for this model; None: off. The snap
    budget is for the reconstructed derivatives (``governor_snap_frac``): the injected loop
    (``derivatives: estimated``) measures ė and sees the vehicle lag."""
    if cfg.governor_max_rad_s is None:
        return None
    g = model.gravity_m_s2
    snap = None if cfg.governor_snap_frac is None or cfg.derivatives is not Derivatives.RECONSTRUCTED \
        else cfg.governor_snap_frac * g * tilt_acc_authority_rad_s2(model)
    return AdaptiveRate(cfg.governor_max_rad_s, cfg.governor_acc_frac * g * math.tan(max_tilt_rad), cfg.governor_jerk_m_s3, snap)


class ReferenceGovernor:
    """δ per NED axis as 8 states: (δ, δ̇, δ̈, δ⃛) of the slow chain, then of the fast one;
    ``state`` None while inactive (δ spent)."""

    def __init__(self, slow_rad_s: float, fast_rad_s: float, dt_s: float,
                 jump_vel_m_s: float | None, jump_acc_m_s2: float,
                 jump_pos_m: float | None = None, adaptive: AdaptiveRate | None = None) -> None:
        self.base_rad_s = slow_rad_s
        self.adaptive = adaptive
        # the slow chain's rates, Φ and (s + ω)⁴ = s⁴ + a₃s³ + … + a₀ as (a₀, a₁, a₂, a₃)
        rates = [slow_rad_s]
        if adaptive is not None:
            n = int((adaptive.max_rad_s - slow_rad_s) / adaptive.grid_rad_s + 1e-9)
            rates += [slow_rad_s + k * adaptive.grid_rad_s for k in range(1, n + 1)]
            self.peaks = unit_peaks()
        self.rates = tuple(rates)
        self._slow = tuple((governor_transition(w, dt_s), (w**4, 4.0 * w**3, 6.0 * w**2, 4.0 * w)) for w in rates)
        wf = fast_rad_s
        self._fast = (governor_transition(wf, dt_s), (wf**4, 4.0 * wf**3, 6.0 * wf**2, 4.0 * wf))
        self.jump_v, self.jump_a, self.jump_p = jump_vel_m_s, jump_acc_m_s2, jump_pos_m
        self.n_anchors = 0
        self.reset()

    def reset(self) -> None:
        self.state: list[list[float]] | None = None
        self._prev_ref: tuple[int, Vec3, Vec3, Vec3, Vec3] | None = None
        self._use(0)

    def _use(self, k: int) -> None:
        """The slow chain at ``self.rates[k]``."""
        self.rate_rad_s = self.rates[k]
        (ps, a_s), (pf, a_f) = self._slow[k], self._fast
        self.phi = (ps, pf)
        self.a = (a_s, a_f)

    def take_over(self, other: ReferenceGovernor) -> None:
        """Continue ``other``'s δ (a hand-over between profiles moves nothing), at its rate."""
        self.state = None if other.state is None else [list(g) for g in other.state]
        self._prev_ref = other._prev_ref
        self.rate_rad_s, self.phi, self.a = other.rate_rad_s, other.phi, other.a

    def choose_rate(self, pos: Vec3, vel: Vec3, ref_acc_m_s2: float) -> int:
        """Index of the fastest rate on the grid (``governor_rad_s`` … ``governor_max_rad_s``)
        whose return from this offset stays within the budgets: the triangle bound
        peak |δ̈| ≤ |δ₀| ω² A_p + |δ̇₀| ω A_v, peak |δ⃛| ≤ |δ₀| ω³ J_p + |δ̇₀| ω² J_v (``unit_peaks``),
        the acceleration budget less what the reference itself asks for; and the velocity
        offset's snap, 4 |δ̇₀| ω³ (its value at the anchor, its peak; ``governor_snap_frac``). The acceleration
        and jerk offsets return on the fast chain and are not counted."""
        ad = self.adaptive
        if ad is None:
            return 0
        p = math.sqrt(pos[0] ** 2 + pos[1] ** 2 + pos[2] ** 2)
        v = math.sqrt(vel[0] ** 2 + vel[1] ** 2 + vel[2] ** 2)
        ap, av, jp, jv = self.peaks
        acc_budget = ad.acc_m_s2 - ref_acc_m_s2
        snap_budget = math.inf if ad.snap_m_s4 is None else ad.snap_m_s4
        best = 0
        for k, w in enumerate(self.rates):
            if (p * w * w * ap + v * w * av <= acc_budget and p * w**3 * jp + v * w * w * jv <= ad.jerk_m_s3
                    and 4.0 * v * w**3 <= snap_budget):
                best = k
            else:
                break
        return best

    @property
    def active(self) -> bool:
        return self.state is not None

    def anchor(self, pos: Vec3, vel: Vec3, acc: Vec3, jerk: Vec3, ref_acc_m_s2: float | None = None) -> None:
        """Start δ at these offsets (vehicle − reference, NED): position and velocity into the
        slow chain, acceleration and jerk into the fast one, so their sum starts at all four.
        Given the reference's horizontal acceleration (m/s²), the slow chain returns at
        ``choose_rate``'s rate; None: at the base rate."""
        self._use(0 if ref_acc_m_s2 is None else self.choose_rate(pos, vel, ref_acc_m_s2))
        self.state = [[pos[i], vel[i], 0.0, 0.0, 0.0, 0.0, acc[i], jerk[i]] for i in range(3)]
        self.n_anchors += 1

    def shift(self, dpos: Vec3) -> None:
        """Add ``dpos`` to δ's position (a change of the feedback's source, see the module)."""
        if self.state is None:
            self.state = [[0.0] * 8 for _ in range(3)]
        for i in range(3):
            self.state[i][0] += dpos[i]

    def position_offset(self) -> Vec3:
        g = self.state
        assert g is not None
        return (g[0][0] + g[0][4], g[1][0] + g[1][4], g[2][0] + g[2][4])

    def jumped(self, t_us: int, ref: FlatReference) -> bool:
        """Whether y*'s position, velocity or acceleration stepped since the last tick: the
        change beyond what the next derivative explains exceeds ``jump_pos_m``, ``jump_vel_m_s``
        or ``jump_acc_m_s2``. A
        smooth reference changes by O(T²) there. Always False with ``jump_vel_m_s`` None."""
        prev = self._prev_ref
        p1, v1, a1 = ref.pos_ned_m, ref.vel_ned_m_s, ref.acc_ned_m_s2
        self._prev_ref = (t_us, p1, v1, a1, ref.jerk_ned_m_s3)
        if prev is None or self.jump_v is None:
            return False
        dt = (t_us - prev[0]) * 1e-6
        _, p0, v0, a0, j0 = prev
        jv, ja = self.jump_v, self.jump_a
        jp = math.inf if self.jump_p is None else self.jump_p
        return any(abs(v1[i] - v0[i] - dt * 0.5 * (a0[i] + a1[i])) > jv or abs(a1[i] - a0[i] - dt * j0[i]) > ja
                   or abs(p1[i] - p0[i] - dt * 0.5 * (v0[i] + v1[i])) > jp
                   for i in range(3))

    def governed(self, pr: Vec3, vr: Vec3, ar: Vec3, jr: Vec3, sr: Vec3) -> tuple[Vec3, Vec3, Vec3, Vec3, Vec3]:
        """y* + δ (position … snap) at this tick, then δ advanced by one period."""
        gov = self.state
        if gov is None:
            return pr, vr, ar, jr, sr
        (a0, a1, a2, a3), (b0, b1, b2, b3) = self.a
        d = [(g[0] + g[4], g[1] + g[5], g[2] + g[6], g[3] + g[7],
              -(a0 * g[0] + a1 * g[1] + a2 * g[2] + a3 * g[3] + b0 * g[4] + b1 * g[5] + b2 * g[6] + b3 * g[7]))
             for g in gov]
        out = tuple((x[0] + d[0][k], x[1] + d[1][k], x[2] + d[2][k]) for k, x in enumerate((pr, vr, ar, jr, sr)))
        self._advance()
        return out  # type: ignore[return-value]

    def _advance(self) -> None:
        """δ⁺ = Φ δ per chain (exact discretisation); off once spent."""
        ps, pf = self.phi
        gov = self.state
        assert gov is not None
        big = 0.0
        for i in range(3):
            g = gov[i]
            n = [ps[r][0] * g[0] + ps[r][1] * g[1] + ps[r][2] * g[2] + ps[r][3] * g[3] for r in range(4)]
            n += [pf[r][0] * g[4] + pf[r][1] * g[5] + pf[r][2] * g[6] + pf[r][3] * g[7] for r in range(4)]
            gov[i] = n
            big = max(big, *map(abs, n))
        if big < 1e-9:
            self.state = None
