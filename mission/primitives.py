"""Trajectory primitives: the degree-9 smoothstep every rest-to-rest move is built on.

    s(τ) = 126τ⁵ − 420τ⁶ + 540τ⁷ − 315τ⁸ + 70τ⁹,   τ ∈ [0, 1]

s(0) = 0, s(1) = 1 and its derivatives 1..4 vanish at both ends, so a move p(t) = p₀ + (p₁ − p₀)·s(t/T)
starts and ends at rest with zero acceleration, jerk and snap: pieces join C⁴, which is what a
differentially flat controller (GPI feeds the snap forward) needs. A move of length d in time T
peaks at speed d·PEAK_RATE/T and acceleration d·PEAK_ACC/T², which is how the users pick T
from their limits.

Users: the analytic trajectories (``mission.analytic_trajectories``: waypoint segments and
the ramped helix/figure-eight phase), the mission planner's polynomial channels
(``mission.trajectory``) and the commander's own moves (``quadsitl.commander.motion``).

Plain floats throughout: these are sampled at the control rate.
"""

from __future__ import annotations

import math

import numpy as np

# s(τ) as polynomial coefficients, ascending powers (index = power)
SMOOTHSTEP9: tuple[float, ...] = (0.0, 0.0, 0.0, 0.0, 0.0, 126.0, -420.0, 540.0, -315.0, 70.0)


def _deriv(c: tuple[float, ...]) -> tuple[float, ...]:
    return tuple(i * c[i] for i in range(1, len(c)))


def _derivs(c: tuple[float, ...], n: int) -> tuple[tuple[float, ...], ...]:
    out = [c]
    for _ in range(n):
        out.append(_deriv(out[-1]))
    return tuple(out)


# s, s′, s″, s‴, s⁗ as coefficient tuples (ascending powers)
SMOOTHSTEP9_DERIVS: tuple[tuple[float, ...], ...] = _derivs(SMOOTHSTEP9, 4)
# ∫₀^τ s dτ′ (for a velocity ramped along s), zero at τ = 0
SMOOTHSTEP9_INTEGRAL_POLY: tuple[float, ...] = (0.0,) + tuple(c / (i + 1) for i, c in enumerate(SMOOTHSTEP9))
# ∫₀¹ s dτ = 1/2, by the symmetry s(τ) + s(1 − τ) = 1
SMOOTHSTEP9_INTEGRAL = 0.5
# max_τ s′(τ) = s′(½)
SMOOTHSTEP9_PEAK_RATE = 630.0 / 256.0
# max_τ |s″(τ)| ≈ 9.372, on a fine grid (set-up only)
SMOOTHSTEP9_PEAK_ACC = float(max(abs(np.polynomial.Polynomial(SMOOTHSTEP9).deriv(2)(np.linspace(0.0, 1.0, 20001)))))


def poly_eval(c: tuple[float, ...], x: float) -> float:
    """Σ c[i]·xⁱ by Horner (ascending coefficients)."""
    acc = 0.0
    for coef in reversed(c):
        acc = acc * x + coef
    return acc


def smoothstep9(tau: float) -> tuple[float, float, float, float, float]:
    """s(τ) and its four derivatives (in τ), clamped: at rest outside [0, 1]."""
    if tau <= 0.0:
        return (0.0, 0.0, 0.0, 0.0, 0.0)
    if tau >= 1.0:
        return (1.0, 0.0, 0.0, 0.0, 0.0)
    t = tau
    # float exponents: libm's pow in Python and in the compiled trajectory kernels alike
    s = t**5.0 * (126.0 + t * (-420.0 + t * (540.0 + t * (-315.0 + 70.0 * t))))
    d1 = t**4.0 * (630.0 + t * (-2520.0 + t * (3780.0 + t * (-2520.0 + 630.0 * t))))
    d2 = t**3.0 * (2520.0 + t * (-12600.0 + t * (22680.0 + t * (-17640.0 + 5040.0 * t))))
    d3 = t**2.0 * (7560.0 + t * (-50400.0 + t * (113400.0 + t * (-105840.0 + 35280.0 * t))))
    d4 = t * (15120.0 + t * (-151200.0 + t * (453600.0 + t * (-529200.0 + 211680.0 * t))))
    return (s, d1, d2, d3, d4)


def ramp_phase(t_s: float, rate: float, ramp_s: float) -> tuple[float, float, float, float, float]:
    """Phase φ(t) = ∫₀ᵗ rate·s(t′/T) dt′ and its four derivatives: a rate ramped up from rest
    over ``ramp_s`` = T along s, then held (plain rate·t without a ramp)."""
    if ramp_s <= 0.0 or t_s >= ramp_s:
        base = rate * (t_s - ramp_s * SMOOTHSTEP9_INTEGRAL) if ramp_s > 0.0 else rate * t_s
        return (base, rate, 0.0, 0.0, 0.0)
    if t_s <= 0.0:
        return (0.0, 0.0, 0.0, 0.0, 0.0)
    tau = t_s / ramp_s
    # ∫₀^τ s, a polynomial of degree 10 (SMOOTHSTEP9_INTEGRAL_POLY in closed form)
    t = tau
    integ = t**6.0 * (21.0 + t * (-60.0 + t * (67.5 + t * (-35.0 + 7.0 * t))))
    s, d1, d2, d3, _ = smoothstep9(tau)
    inv = 1.0 / ramp_s
    return (rate * ramp_s * integ, rate * s, rate * d1 * inv, rate * d2 * inv * inv, rate * d3 * inv**3.0)


def wrap_pi(a: float) -> float:
    """An angle wrapped to [-π, π)."""
    return (a + math.pi) % (2.0 * math.pi) - math.pi
