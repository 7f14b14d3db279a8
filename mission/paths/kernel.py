"""The curves as flat data, and the per-tick path arithmetic on that data: σ and its
derivatives, the warm-started projection (Newton on Φ = 0) and the arc length.

Why: the controllers project onto the path and differentiate it every control tick; the
curve classes (``curves``, ``spline``) are the API and the readable definition, but a
compiled kernel cannot call their methods. So every curve also describes itself as data,
``curve.kernel_data`` = ``(kind, P, C, knots, mids, grid, cum)``:

- ``kind``: ``LINE``, ``HELIX``, ``POLY`` or ``SPLINE``;
- ``P``: the curve's scalars (line: origin, direction; helix: centre, r, b, ρ, ±1, θ₀;
  poly graph: z, number of coefficients; spline: closed (0/1), period, segment count);
- ``C``: coefficients, flat (poly graph: the 6 derivative polynomials, each padded to the
  coefficient count; spline: segment × order × axis × 8 Taylor coefficients, padded);
- ``knots``, ``mids``: the spline's knots and segment midpoints; ``grid``, ``cum``: the
  arc-length table (``curves.ArcTable``) of a curve whose parameter is not arc length.

The functions below are plain Python on that data, written so that numba compiles them
unchanged (``quadsitl.control.path_kernels`` does, at set-up): tuples of floats for the
Python kernel (fast there), float64 arrays for the compiled one (``as_arrays``). They do the
classes' arithmetic in the classes' order, so σ and its derivatives equal the classes' to
the bit (a test checks it); padding zeros only add exact zeros to a Horner sum.
"""

from __future__ import annotations

import math

import numpy as np

LINE, HELIX, POLY, SPLINE = 0, 1, 2, 3
SPLINE_TAYLOR = 8  # coefficients per Taylor polynomial of a degree-7 spline piece

# 5-point Gauss–Legendre on [0, 1]: the same nodes and weights as ``curves._GL_X``/``_GL_W``.
_GL = ((0.04691007703066802, 0.11846344252809454), (0.23076534494715845, 0.23931433524968324),
       (0.5, 0.28444444444444444), (0.7692346550528415, 0.23931433524968324),
       (0.9530899229693319, 0.11846344252809454))

_NONE = (0.0,)  # the data a curve kind does not use


def set_kernel_data(curve, data) -> None:
    """Give a (frozen) curve its ``kernel_data`` (tuples, the Python kernel's form) and its
    ``kernel_arrays`` (contiguous float64 arrays, the compiled kernel's), at set-up."""
    kind, *rest = data
    object.__setattr__(curve, "kernel_data", data)
    object.__setattr__(curve, "kernel_arrays",
                       (kind, *(np.ascontiguousarray(x, dtype=np.float64) for x in rest)))


def _horner(C, base, n, h):
    acc = 0.0
    for j in range(n - 1, -1, -1):
        acc = acc * h + C[base + j]
    return acc


def bisect(xs, n, x):
    """Index i of the interval [xs[i], xs[i+1]) holding x, clamped to 0 … n − 2."""
    lo, hi = 0, n - 2
    if x <= xs[0]:
        return 0
    if x >= xs[n - 1]:
        return hi
    while lo < hi:
        mid = (lo + hi + 1) // 2
        if xs[mid] <= x:
            lo = mid
        else:
            hi = mid - 1
    return lo


def derivs(data, lam):
    """(σ, σ′, …, σ⁽⁵⁾) at native parameter ``lam``, as ``curve.derivs(lam, 5)``."""
    kind, P, C, knots, mids = data[0], data[1], data[2], data[3], data[4]
    z3 = (0.0, 0.0, 0.0)
    if kind == LINE:
        d = (P[3], P[4], P[5])
        return ((P[0] + lam * d[0], P[1] + lam * d[1], P[2] + lam * d[2]), d, z3, z3, z3, z3)
    if kind == HELIX:
        r, b, rho = P[3], P[4], P[5]
        w = P[6] / rho
        th = P[7] + w * lam
        c, s = math.cos(th), math.sin(th)
        p0 = (P[0] + r * c, P[1] + r * s, P[2] - b * lam / rho)
        w2 = w * w
        w3 = w2 * w
        w4 = w3 * w
        w5 = w4 * w
        # d^k/dλ^k of (cos θ, sin θ) = w^k (cos(θ + kπ/2), sin(θ + kπ/2))
        return (p0, (r * w * -s, r * w * c, -b / rho), (r * w2 * -c, r * w2 * -s, 0.0),
                (r * w3 * s, r * w3 * -c, 0.0), (r * w4 * c, r * w4 * s, 0.0),
                (r * w5 * -s, r * w5 * c, 0.0))
    if kind == POLY:
        n = int(P[1])
        y0, y1, y2 = _horner(C, 0, n, lam), _horner(C, n, n, lam), _horner(C, 2 * n, n, lam)
        y3, y4, y5 = _horner(C, 3 * n, n, lam), _horner(C, 4 * n, n, lam), _horner(C, 5 * n, n, lam)
        return ((lam, y0, P[0]), (1.0, y1, 0.0), (0.0, y2, 0.0), (0.0, y3, 0.0), (0.0, y4, 0.0),
                (0.0, y5, 0.0))
    # SPLINE
    x = lam
    if P[0] > 0.5:  # closed: wrap onto one period
        x = lam - math.floor(lam / P[1]) * P[1]
    i = bisect(knots, int(P[2]) + 1, x)
    h = x - mids[i]
    base = i * 6 * 3 * SPLINE_TAYLOR
    out = []
    for order in range(6):
        o = base + order * 3 * SPLINE_TAYLOR
        out.append((_horner(C, o, SPLINE_TAYLOR, h), _horner(C, o + SPLINE_TAYLOR, SPLINE_TAYLOR, h),
                    _horner(C, o + 2 * SPLINE_TAYLOR, SPLINE_TAYLOR, h)))
    return (out[0], out[1], out[2], out[3], out[4], out[5])


def newton(data, px, py, pz, lam, iters):
    """Newton on Φ(λ) = (σ(λ) − p)·σ′(λ) = 0 from ``lam``, with a step limit (the projection's
    inner solve, ``projection.project``); returns (λ, distance, G_λ, converged, |σ′(λ)|²)."""
    g = 0.0
    for _ in range(iters):
        d = derivs(data, lam)
        s0, s1, s2 = d[0], d[1], d[2]
        ex, ey, ez = s0[0] - px, s0[1] - py, s0[2] - pz
        phi = ex * s1[0] + ey * s1[1] + ez * s1[2]
        sp2 = s1[0] * s1[0] + s1[1] * s1[1] + s1[2] * s1[2]
        g = sp2 + ex * s2[0] + ey * s2[1] + ez * s2[2]
        lim = 0.5 * (1.0 + math.sqrt(ex * ex + ey * ey + ez * ez)) / math.sqrt(sp2)
        if g > 1e-3 * sp2:
            step = -phi / g
        else:  # not a minimum here: walk downhill on the distance instead
            step = -math.copysign(lim, phi)
        if step > lim:
            step = lim
        elif step < -lim:
            step = -lim
        lam += step
        if abs(step) < 1e-12 * (1.0 + abs(lam)):
            return _at(data, px, py, pz, lam, g, g > 0.0)
    return _at(data, px, py, pz, lam, g, False)


def _at(data, px, py, pz, lam, g, ok):
    d = derivs(data, lam)
    s0, s1 = d[0], d[1]
    ex, ey, ez = s0[0] - px, s0[1] - py, s0[2] - pz
    return (lam, math.sqrt(ex * ex + ey * ey + ez * ez), g, ok,
            s1[0] * s1[0] + s1[1] * s1[1] + s1[2] * s1[2])


def yaw_profile(mode, yaw, amp, k, phase, s_m):
    """f(s), f′(s), f″(s) of the yaw command (``YawCommand.profile``): mode 1 the sine
    yaw + amp·sin(k·s + phase), otherwise (0, fixed) the constant yaw."""
    if mode == 1:
        a = k * s_m + phase
        c, sn = math.cos(a), math.sin(a)
        return (yaw + amp * sn, amp * k * c, -amp * k * k * sn)
    return (yaw, 0.0, 0.0)


def _speed(data, lam):
    d1 = derivs(data, lam)[1]
    return math.sqrt(d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2])


def arc_length(data, lam):
    """S(λ), as ``curve.arc_length(lam)``: the arc-length table plus Gauss–Legendre on the rest
    of the interval (``curves.ArcTable.s``), laps added on a closed spline."""
    kind, P, grid, cum = data[0], data[1], data[5], data[6]
    if kind == LINE or kind == HELIX:
        return lam
    x, laps = lam, 0.0
    if kind == SPLINE and P[0] > 0.5:
        laps = math.floor(lam / P[1])
        x = lam - laps * P[1]
    n = len(grid)
    i = bisect(grid, n, x)
    a = grid[i]
    h = x - a
    acc = 0.0
    for k in range(5):
        acc += _GL[k][1] * _speed(data, a + _GL[k][0] * h)
    s = cum[i] + h * acc
    if kind == SPLINE and P[0] > 0.5:
        return laps * (cum[n - 1] - cum[0]) + s
    return s


class Installed:
    """The path kernels in use: these Python ones, or the compiled ones that
    ``quadsitl.control.path_kernels.install`` puts here at set-up (``mission`` compiles
    nothing itself); ``project`` and the curves' ``arc_length`` call through here, so every
    caller gets the compiled kernels once a path-flying controller is built. ``arrays``:
    whether they take the curves' ``kernel_arrays`` (compiled) or ``kernel_data``."""

    newton = staticmethod(newton)
    derivs = staticmethod(derivs)
    arc_length = staticmethod(arc_length)
    arrays = False

    @classmethod
    def use(cls, newton, derivs, arc_length, arrays: bool) -> None:
        cls.newton, cls.derivs, cls.arc_length = staticmethod(newton), staticmethod(derivs), staticmethod(arc_length)
        cls.arrays = arrays

    @classmethod
    def data(cls, curve) -> tuple:
        """``curve``'s data in the form the installed kernels take."""
        return curve.kernel_arrays if cls.arrays else curve.kernel_data


__all__ = ["Installed", "HELIX", "LINE", "POLY", "SPLINE", "arc_length", "bisect", "set_kernel_data", "derivs", "newton", "yaw_profile", "_NONE"]
