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

import numpy as np

from mission.flat_reference import FlatReference

Vec3 = tuple[float, float, float]


def governor_transition(omega_rad_s: float, dt_s: float) -> tuple[tuple[float, ...], ...]:
    """Φ = exp(A T) of the governor's δ⁽⁴⁾ = −(s + ω)⁴-companion dynamics, states (δ, δ̇, δ̈, δ⃛)."""
    from scipy.linalg import expm

    w = omega_rad_s
    a = np.zeros((4, 4))
    a[0, 1] = a[1, 2] = a[2, 3] = 1.0
    a[3] = (-(w**4), -4.0 * w**3, -6.0 * w**2, -4.0 * w)
    return tuple(tuple(float(v) for v in row) for row in expm(a * dt_s))


class ReferenceGovernor:
    """δ per NED axis as 8 states: (δ, δ̇, δ̈, δ⃛) of the slow chain, then of the fast one;
    ``state`` None while inactive (δ spent)."""

    def __init__(self, slow_rad_s: float, fast_rad_s: float, dt_s: float,
                 jump_vel_m_s: float | None, jump_acc_m_s2: float) -> None:
        self.phi = (governor_transition(slow_rad_s, dt_s), governor_transition(fast_rad_s, dt_s))
        # (s + ω)⁴ = s⁴ + a₃s³ + … + a₀, as (a₀, a₁, a₂, a₃), slow chain then fast chain
        self.a = tuple((w**4, 4.0 * w**3, 6.0 * w**2, 4.0 * w) for w in (slow_rad_s, fast_rad_s))
        self.jump_v, self.jump_a = jump_vel_m_s, jump_acc_m_s2
        self.n_anchors = 0
        self.reset()

    def reset(self) -> None:
        self.state: list[list[float]] | None = None
        self._prev_ref: tuple[int, Vec3, Vec3, Vec3] | None = None

    def take_over(self, other: ReferenceGovernor) -> None:
        """Continue ``other``'s δ (a hand-over between profiles moves nothing)."""
        self.state = None if other.state is None else [list(g) for g in other.state]
        self._prev_ref = other._prev_ref

    @property
    def active(self) -> bool:
        return self.state is not None

    def anchor(self, pos: Vec3, vel: Vec3, acc: Vec3, jerk: Vec3) -> None:
        """Start δ at these offsets (vehicle − reference, NED): position and velocity into the
        slow chain, acceleration and jerk into the fast one, so their sum starts at all four."""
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
        """Whether y*'s velocity or acceleration stepped since the last tick: the change beyond
        what the next derivative explains exceeds ``jump_vel_m_s`` or ``jump_acc_m_s2``. A
        smooth reference changes by O(T²) there. Always False with ``jump_vel_m_s`` None."""
        prev = self._prev_ref
        v1, a1 = ref.vel_ned_m_s, ref.acc_ned_m_s2
        self._prev_ref = (t_us, v1, a1, ref.jerk_ned_m_s3)
        if prev is None or self.jump_v is None:
            return False
        dt = (t_us - prev[0]) * 1e-6
        _, v0, a0, j0 = prev
        jv, ja = self.jump_v, self.jump_a
        return any(abs(v1[i] - v0[i] - dt * 0.5 * (a0[i] + a1[i])) > jv or abs(a1[i] - a0[i] - dt * j0[i]) > ja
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
