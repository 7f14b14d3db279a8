"""The projection ϖ(p) = argmin_λ ‖p − σ(λ)‖ of the TFL paper (eq. 9), made robust.

ϖ is the closest point only inside a tube narrower than the local radius of curvature.
The stationarity condition is Φ(λ) = (σ(λ) − p)·σ′(λ) = 0 and its λ-derivative is

    G_λ = |σ′|² + (σ − p)·σ″        (> 0 ⇔ a strict local minimum of the distance),

so inside the tube G_λ > 0, and G_λ → 0 at the centres of curvature (where ϖ stops being
smooth). ``project`` Newton-solves Φ = 0 from a warm start (the previous λ), falls back to a
global search from the curve's ``seeds`` when there is no warm start or Newton fails, keeps
λ unwrapped on closed curves (the result is the branch nearest the warm start, not λ mod
period), and reports leaving the tube (G_λ/|σ′|² below a margin, or farther than the tube
radius) and running past the end of an open curve.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mission.paths import kernel
from mission.paths.curves import Vec3

G_MARGIN = 0.2  # in the tube while G_λ/|σ′|² > this (distance < 80 % of the radius of curvature)


@dataclass(frozen=True, slots=True, kw_only=True)
class Projection:
    lam: float  # native parameter (unwrapped on closed curves)
    dist_m: float
    g_lam: float  # G_λ = |σ′|² + (σ − p)·σ″
    in_tube: bool
    beyond_end: bool  # past the end of an open curve's domain
    reason: str = ""  # why not in the tube


def tube_reason(g_lam: float, sp2: float, dist_m: float, tube_radius_m: float) -> str:
    """Why a projection with G_λ ``g_lam``, |σ′|² ``sp2`` at ``dist_m`` is not in the tube
    ("" when it is)."""
    if g_lam <= G_MARGIN * sp2:
        return "too close to a centre of curvature (projection not smooth)"
    if dist_m > tube_radius_m:
        return f"{dist_m:.2f} m from the path, tube radius {tube_radius_m:.2f} m"
    return ""


def _newton(curve, p: Vec3, lam: float, iters: int) -> tuple[float, float, float, bool, float]:
    """Newton on Φ = 0 with a step limit (``kernel.newton``); returns (λ, dist, G, converged,
    |σ′|² at λ)."""
    return kernel.Installed.newton(kernel.Installed.data(curve), float(p[0]), float(p[1]), float(p[2]),
                                   float(lam), iters)


def project(curve, p: Vec3, guess: float | None = None, *, tube_radius_m: float = math.inf,
            iters: int = 12) -> Projection:
    """Closest point of ``curve`` to ``p`` (NED m), warm-started from ``guess`` if given."""
    best = None
    sp2 = math.nan
    if guess is not None:
        lam, dist, g, ok, sp2 = _newton(curve, p, guess, iters)
        if ok:
            best = (lam, dist, g)
    if best is None:
        for seed in curve.seeds(p):
            lam, dist, g, ok, _ = _newton(curve, p, seed, 3 * iters)
            if g > 0.0 and (best is None or dist < best[1] - 1e-12):
                best = (lam, dist, g)
        if best is None:  # nothing converged: report the nearest seed, out of the tube
            seeds = curve.seeds(p)
            lam = min(seeds, key=lambda s: math.dist(curve.derivs(s, 0)[0], p))
            best = (lam, math.dist(curve.derivs(lam, 0)[0], p), 0.0)
        if guess is not None and curve.closed:  # unwrap onto the branch nearest the guess
            per = curve.period
            lam = best[0] + per * round((guess - best[0]) / per)
            best = (lam, best[1], best[2])
        sp = curve.derivs(best[0], 1)[1]
        sp2 = sp[0] * sp[0] + sp[1] * sp[1] + sp[2] * sp[2]
    lam, dist, g = best
    lo, hi = curve.param_range
    beyond = (not curve.closed) and (lam < lo or lam > hi)
    reason = tube_reason(g, sp2, dist, tube_radius_m)
    return Projection(lam=lam, dist_m=dist, g_lam=g, in_tube=not reason, beyond_end=beyond,
                      reason=reason)
