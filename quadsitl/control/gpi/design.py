"""GPI controller profile, pole placement and discretisation (load time: numpy/scipy).

Per translational axis (x, y, z in frame P) the compensator is the paper's eq. 51,

    Υ − y*⁽⁴⁾ = −C(s) e,   C(s) = (k₃s³ + k₂s² + k₁s + k₀) / (s³ + k₆s² + k₅s + k₄),   e = y − y*,

which with y⁽⁴⁾ = Υ closes the 7th-order loop of eq. 52–53,
s⁷ + k₆s⁶ + k₅s⁵ + k₄s⁴ + k₃s³ + k₂s² + k₁s + k₀. For ψ (ψ̈ = τψ) the paper's Fig. 2 block,
τψ − ψ̈* = −(k₁s + k₀)/(s + k₂) e_ψ, closes s³ + k₂s² + k₁s + k₀. So the k's are the
coefficients of the desired characteristic polynomial, which the profile gives per axis as

- ``omega_rad_s`` and ``zeta``: (s² + 2ζωs + ω²)³ (s + ρω) (translation), (s² + 2ζωs + ω²)(s + ρω) (yaw);
  the injected loop (``derivatives: estimated``) (s² + 2ζωs + ω²)(s + ρω)(s² + 2ζω_i s + ω_i²),
  ω_i = ``inner_rad_s`` (default ω), ρ = ``real_scale`` (default 1);
- ``poles``: explicit roots as ``[re, im]`` pairs (complex ones with their conjugates);
- ``coefficients``: the k's themselves, highest power first (k₆ … k₀, or k₂ … k₀).

Loading refuses a polynomial that is not Hurwitz (SchemaError naming the axis and the root).

High-frequency roll-off (``rolloff: r``, not in the paper): eq. 51 is bi-proper, C(∞) = k₃,
so position-fix noise reaches the commanded snap with gain k₃ (≈ 1.2·10⁵ s⁻⁴ at 8 rad/s:
1 mm of motion-capture noise → 120 m/s⁴). With r > 0 the discrete compensator gets r more
poles but keeps a numerator of the paper's order, so it is strictly proper and falls off as
1/s^r above ``rolloff_rad_s``; the closed loop keeps the 7 designed poles exactly and has r
more at −rolloff_rad_s. r = 0 is eq. 51 itself.

Defaults (x, y, z: ω = 6 rad/s, ζ = 0.9, one roll-off pole at 40 rad/s; ψ: ω = 4 rad/s;
thrust motor-lag lead on, the model's drag fed forward) are chosen over the flight envelope,
not one file: 9 rad/s (x, y) flies the disturbed helix best (0.38 cm) but shakes on the
envelope's noisier fixes and slower rotors (5 mm, 46 ms: 26 cm RMS on a waypoint run in
4 m/s wind, 2.4 cm at 6 rad/s); 6 rad/s with the drag fed forward keeps the 3.2 m/s circle
at 2.0 cm (PID 4.1 cm). Slower or noisier position fixes need lower ω (the ``gps`` preset).

Discretisation (``discretisation:``, default ``pole_matched``): a compensator of the same
structure and order as eq. 51 (3rd/3rd; yaw 1st/1st) is designed directly for the sampled
plant — the chain of integrators x⁽⁴⁾ = Υ with Υ held over the controller period (the z axis:
its thrust-mean variant) — by solving the Diophantine equation of ``pole_matched``, so that
the sampled closed loop has exactly the poles z = e^{pT} of the continuous design. It is
realised in δ-operator form (δ = (z − 1)/T), x⁺ = x + T(A x + B e), v = C x + D e, because at
500 Hz all z-poles lie within 1 % of 1 and z-domain coefficients lose all precision.
As T → 0 it tends to eq. 51. Why not Tustin: the 7th-order loop is a near-cancellation of
large terms (k₃ ≈ 10³ at ω = 3 rad/s), so the half-period lag of the held input moves the
poles by 10–20 % even at 500 Hz (test_design shows it); ``tustin`` and ``zoh`` (equivalents
of C(s)) remain selectable for comparison. Loading checks that the sampled closed loop is
stable, so a bandwidth too high for the rate is refused at load time.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from qsconfig import SchemaError
from quadsitl.control.gpi.config import AxisPoles, Discretisation


@dataclass(frozen=True, slots=True, kw_only=True)
class InjectedGains:
    """State-feedback gains of ``Derivatives.ESTIMATED`` for one axis, on (∫e, e, ė, ë, e⃛):
    Υ = y*⁽⁴⁾ − Σ kᵢ xᵢ, the integral advanced as ∫e⁺ = ∫e + T e."""

    k: tuple[float, float, float, float, float]
    poles: tuple[complex, ...]  # designed continuous closed-loop poles


def _tf2ss(num: np.ndarray, den: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """The controllable canonical state space of the proper SISO transfer function num/den
    (the form and arithmetic of ``scipy.signal.tf2ss``, here so that building a controller does
    not import scipy.signal: about a second at every start)."""
    den = np.atleast_1d(np.asarray(den, dtype=float))
    num = np.atleast_1d(np.asarray(num, dtype=float))
    num, den = num / den[0], den / den[0]
    n = len(den) - 1
    if len(num) > n + 1:
        raise ValueError("improper transfer function")
    num = np.concatenate((np.zeros(n + 1 - len(num)), num))
    if n == 0:
        return np.zeros((0, 0)), np.zeros((0, 1)), np.zeros((1, 0)), np.array([[num[0]]])
    a = np.vstack((-den[1:][None, :], np.eye(n - 1, n)))
    b = np.eye(n, 1)
    c = (num[1:] - num[0] * den[1:])[None, :]
    return a, b, c, np.array([[num[0]]])


def _ss2tf(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: float) -> tuple[np.ndarray, np.ndarray]:
    """Numerator and denominator of the SISO system (a, b, c, d): den = det(sI − A),
    num = det(sI − A + BC) + (d − 1) den (as ``scipy.signal.ss2tf``)."""
    den = np.poly(a)
    num = np.poly(a - b @ c) + (d - 1.0) * den
    return num, den


def design_injected(axis: AxisPoles, dt_s: float, path: str, thrust_mean: bool = False) -> InjectedGains:
    """Gains of the estimated-state-injection loop (see ``Derivatives``): Ackermann's formula
    in δ form on the sampled chain of four integrators augmented by the integral of e, with
    the δ-poles (e^{p T} − 1)/T of the 5 designed poles."""
    if axis.rolloff:
        raise SchemaError(f"{path}.rolloff", "needs derivatives: reconstructed (the injected loop has no compensator to roll off)")
    _, roots = characteristic(axis, 5, path)
    ap, bp, cc = _zoh_chain_delta(4, dt_s, thrust_mean)
    a = np.zeros((5, 5))
    a[0, 1:] = cc[0]
    a[1:, 1:] = ap
    b = np.zeros((5, 1))
    b[1:, 0] = bp[:, 0]
    lam = (np.exp(roots * dt_s) - 1.0) / dt_s
    phi = _matrix_poly(np.real(np.poly(lam)), a)
    ctrb = np.hstack([np.linalg.matrix_power(a, i) @ b for i in range(5)])
    gain = np.linalg.solve(ctrb.T, np.eye(5)[:, -1]) @ phi
    rho = max(abs(1.0 + dt_s * np.linalg.eigvals(a - b @ gain.reshape(1, -1))))
    if not rho < 1.0:
        raise SchemaError(path, f"poles too fast for the controller period {dt_s * 1e3:.3g} ms: the sampled closed loop is unstable (spectral radius {rho:.4f})")
    return InjectedGains(k=tuple(float(v) for v in gain), poles=tuple(complex(r) for r in roots))  # type: ignore[arg-type]


def _matrix_poly(coeffs: np.ndarray, a: np.ndarray) -> np.ndarray:
    """Σ cᵢ Aⁿ⁻ⁱ (Horner), coefficients highest power first."""
    out = np.zeros_like(a)
    for c in coeffs:
        out = out @ a + c * np.eye(a.shape[0])
    return out


@dataclass(frozen=True, slots=True, kw_only=True)
class DiscreteCompensator:
    """δ-operator form, x⁺ = x + T (A x + B e), v = C x + D e (n = 3 for x, y, z; 1 for ψ).

    The δ form (δ = (z − 1)/T) keeps the coefficients well conditioned at 500 Hz, where every
    z-domain pole sits within 1 % of z = 1. Plain floats."""

    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    c: tuple[float, ...]
    d: float
    dt_s: float
    k: tuple[float, ...]  # the paper's gains, k_{n-1} … k_0 (= characteristic coefficients)
    poles: tuple[complex, ...]  # designed continuous closed-loop poles


def anti_windup_gain(comp: DiscreteCompensator, rate_rad_s: float) -> tuple[float, ...]:
    """L of the observer-form anti-windup (AntiWindup.OBSERVER): eig(A − L C) of the δ-form
    compensator at δ = (e^{−ω T} − 1)/T, all of them (Ackermann's formula on the dual pair
    (Aᵀ, Cᵀ), which allows the repeated root)."""
    a = np.array(comp.a)
    c = np.array(comp.c).reshape(1, -1)
    n = a.shape[0]
    lam = (math.exp(-rate_rad_s * comp.dt_s) - 1.0) / comp.dt_s
    phi = np.eye(n)
    for _ in range(n):
        phi = phi @ (a - lam * np.eye(n))  # (A − λ)ⁿ: the desired characteristic polynomial at A
    obs = np.vstack([c @ np.linalg.matrix_power(a, k) for k in range(n)])
    en = np.zeros((n, 1))
    en[-1, 0] = 1.0
    gain = phi @ np.linalg.solve(obs, en)
    return tuple(float(v) for v in gain[:, 0])


def characteristic(axis: AxisPoles, order: int, path: str) -> tuple[np.ndarray, np.ndarray]:
    """Monic characteristic polynomial (highest power first) and its roots; Hurwitz-checked."""
    if axis.coefficients is not None:
        if len(axis.coefficients) != order:
            raise SchemaError(f"{path}.coefficients", f"needs {order} coefficients (k{order - 1} … k0), got {len(axis.coefficients)}")
        poly = np.concatenate(([1.0], np.asarray(axis.coefficients, float)))
        roots = np.roots(poly)
    elif axis.poles is not None:
        if len(axis.poles) != order:
            raise SchemaError(f"{path}.poles", f"needs {order} poles, got {len(axis.poles)}")
        roots = np.array([complex(re, im) for re, im in axis.poles])
        for r in roots:
            if r.imag != 0.0 and not np.any(np.isclose(roots, r.conjugate(), rtol=1e-9, atol=1e-12)):
                raise SchemaError(f"{path}.poles", f"pole {r:.4g} has no conjugate: the gains would not be real")
        poly = np.real(np.poly(roots))
    else:
        w, z = float(axis.omega_rad_s), axis.zeta  # type: ignore[arg-type]
        pairs = [w] * ((order - 1) // 2)
        if axis.inner_rad_s is not None:
            if order != 5:
                raise SchemaError(f"{path}.inner_rad_s", "needs derivatives: estimated (the injected loop's 5 poles)")
            pairs[-1] = float(axis.inner_rad_s)
        poly = np.array([1.0])
        for wp in pairs:
            poly = np.polymul(poly, [1.0, 2.0 * z * wp, wp * wp])
        poly = np.polymul(poly, [1.0, axis.real_scale * w])
        roots = np.roots(poly)
    worst = max(roots, key=lambda r: r.real)
    if not worst.real < 0.0:
        raise SchemaError(
            path,
            f"characteristic polynomial is not Hurwitz: root {worst:.4g} has real part ≥ 0 "
            f"(coefficients {', '.join(f'{c:.4g}' for c in poly[1:])})",
        )
    return poly, roots


def design_axis(axis: AxisPoles, order: int, dt_s: float, method: Discretisation, path: str,
                thrust_mean: bool = False) -> DiscreteCompensator:
    """Gains of eq. 51 (order 7) or of the yaw block (order 3), discretised.

    ``thrust_mean``: the axis is driven through the thrust's dynamic extension, whose sampled
    form differs from a plain ZOH chain (see ``_zoh_chain_delta``)."""
    poly, roots = characteristic(axis, order, path)
    k = poly[1:]  # k_{order-1} … k_0
    m = (order - 1) // 2  # compensator order: 3 (translation) or 1 (yaw)
    den = np.concatenate(([1.0], k[:m]))  # s^m + k6 s² + k5 s + k4  (yaw: s + k2)
    num = k[m:]  # k3 s³ + … + k0                                     (yaw: k1 s + k0)
    if axis.rolloff and method is not Discretisation.POLE_MATCHED:
        raise SchemaError(f"{path}.rolloff", "needs discretisation: pole_matched")
    if method is Discretisation.POLE_MATCHED:
        extra = np.full(axis.rolloff, -axis.rolloff_rad_s)
        wnum, wden = pole_matched(np.concatenate((roots, extra)), (order + 1) // 2, m, dt_s, thrust_mean, axis.rolloff)
        aw, bw, cw, dw = _tf2ss(wnum, wden)
        m += axis.rolloff
    else:
        from scipy import signal  # lazy: the equivalents of C(s) are flown only for comparison

        a, b, c, d = _tf2ss(num, den)
        ad, bd, cw, dw, _ = signal.cont2discrete((a, b, c, d), dt_s, method="bilinear" if method is Discretisation.TUSTIN else "zoh")
        aw, bw = (ad - np.eye(m)) / dt_s, bd / dt_s
    comp = DiscreteCompensator(
        a=tuple(tuple(float(v) for v in row) for row in aw),
        b=tuple(float(v) for v in bw[:, 0]),
        c=tuple(float(v) for v in cw[0]),
        d=float(dw[0, 0]),
        dt_s=dt_s,
        k=tuple(float(v) for v in k),
        poles=tuple(complex(r) for r in roots) + tuple(complex(-axis.rolloff_rad_s) for _ in range(axis.rolloff if method is Discretisation.POLE_MATCHED else 0)),
    )
    rho = max(abs(1.0 + dt_s * np.linalg.eigvals(sampled_closed_loop(comp, (order + 1) // 2, thrust_mean))))
    if not rho < 1.0:
        raise SchemaError(path, f"poles too fast for the controller period {dt_s * 1e3:.3g} ms: the sampled closed loop is unstable (spectral radius {rho:.4f})")
    return comp


def _zoh_chain_delta(n: int, dt_s: float, thrust_mean: bool = False) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """δ-form of the chain of n integrators sampled with a ZOH: ((e^{AT} − I)/T, ∫e^{As}ds B/T, C),
    exact from the finite series (A is nilpotent).

    ``thrust_mean`` (n = 4, the z axis): the controller integrates u, u̇ exactly with ü held
    and sends the *mean* of u over the period, held — so z̈ is piecewise constant at
    ā = a + T j/2 + T² s/6 and only the position row differs from the plain chain:
    z⁺ = z + T ż + T²/2 a + T³/4 j + T⁴/12 s (plain chain: T³/6, T⁴/24)."""
    ac = np.diag(np.ones(n - 1), 1)  # states (y, ẏ, …)
    bc = np.zeros((n, 1))
    bc[-1, 0] = 1.0
    cc = np.zeros((1, n))
    cc[0, 0] = 1.0
    a_d = np.zeros((n, n))
    b_d = np.zeros((n, 1))
    power = np.eye(n)
    for k in range(n):
        b_d += power @ bc * dt_s**k / math.factorial(k + 1)
        power = power @ ac
        a_d += power * dt_s**k / math.factorial(k + 1)
    if thrust_mean:
        a_d[0, 3] = dt_s**2 / 4.0
        b_d[0, 0] = dt_s**3 / 12.0
    return a_d, b_d, cc


def pole_matched(roots: np.ndarray, plant_order: int, comp_order: int, dt_s: float,
                 thrust_mean: bool = False, rolloff: int = 0) -> tuple[np.ndarray, np.ndarray]:
    """Compensator N_c(δ)/D_c(δ) (orders m/m, D_c monic, δ = (z − 1)/T) for the sampled chain of
    integrators G(δ) = B_p(δ)/δⁿ, from the Diophantine equation
    δⁿ D_c(δ) + B_p(δ) N_c(δ) = Π (δ − (e^{p_i T} − 1)/T) — n + m = 2m + 1 unknowns and equations.
    The sampled closed loop then has exactly the poles z_i = e^{p_i T}. With ``rolloff`` = r
    the denominator has order m + r and the numerator stays of order m (strictly proper for
    r > 0): still n + m + r unknowns for n + m + r equations, with r more roots given."""
    ap, bp, cc = _zoh_chain_delta(plant_order, dt_s, thrust_mean)
    num_p, _ = _ss2tf(ap, bp, cc, 0.0)
    num_p = np.real(num_p)
    den_p = np.concatenate(([1.0], np.zeros(plant_order)))  # δⁿ
    target = np.real(np.poly((np.exp(np.asarray(roots) * dt_s) - 1.0) / dt_s))
    n, m, r = plant_order, comp_order, rolloff
    big = m + r  # order of D_c
    size = n + big + 1
    cols = []
    for i in range(big):  # D_c coefficient of δ^i (i < big; δ^big has 1)
        basis = np.zeros(big + 1)
        basis[big - i] = 1.0
        cols.append(np.polymul(den_p, basis))
    for i in range(m + 1):  # N_c coefficient of δ^i (i ≤ m)
        basis = np.zeros(m + 1)
        basis[m - i] = 1.0
        cols.append(np.polymul(num_p, basis))
    mat = np.zeros((size, big + m + 1))
    for j, col in enumerate(cols):
        col = np.trim_zeros(col, "f") if len(col) > size else col
        mat[size - len(col):, j] = col
    rhs = target - np.polymul(den_p, np.concatenate(([1.0], np.zeros(big))))  # move δⁿ δ^(m+r) over
    sol = np.linalg.solve(mat[1:], rhs[1:])  # the leading (monic) row holds by construction
    return sol[big:][::-1], np.concatenate(([1.0], sol[:big][::-1]))


def sampled_closed_loop(comp: DiscreteCompensator, plant_order: int, thrust_mean: bool = False) -> np.ndarray:
    """δ-form state matrix of the discrete loop: chain of ``plant_order`` integrators with its
    input held over the period (ZOH), fed by v = −(C x + D e), e = y (reference zero).
    Its eigenvalues w give the z-plane poles z = 1 + T w."""
    ap, bp, cc = _zoh_chain_delta(plant_order, comp.dt_s, thrust_mean)
    a = np.array(comp.a)
    b = np.array(comp.b).reshape(-1, 1)
    c = np.array(comp.c).reshape(1, -1)
    top = np.hstack((ap - bp @ (comp.d * cc), -bp @ c))
    bottom = np.hstack((b @ cc, a))
    return np.vstack((top, bottom))
