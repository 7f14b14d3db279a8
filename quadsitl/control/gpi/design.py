"""GPI controller profile, pole placement and discretisation (load time: numpy/scipy).

Per translational axis (x, y, z in frame P) the compensator is the paper's eq. 51,

    Υ − y*⁽⁴⁾ = −C(s) e,   C(s) = (k₃s³ + k₂s² + k₁s + k₀) / (s³ + k₆s² + k₅s + k₄),   e = y − y*,

which with y⁽⁴⁾ = Υ closes the 7th-order loop of eq. 52–53,
s⁷ + k₆s⁶ + k₅s⁵ + k₄s⁴ + k₃s³ + k₂s² + k₁s + k₀. For ψ (ψ̈ = τψ) the paper's Fig. 2 block,
τψ − ψ̈* = −(k₁s + k₀)/(s + k₂) e_ψ, closes s³ + k₂s² + k₁s + k₀. So the k's are the
coefficients of the desired characteristic polynomial, which the profile gives per axis as

- ``omega_rad_s`` and ``zeta``: (s² + 2ζωs + ω²)³ (s + ω) (translation), (s² + 2ζωs + ω²)(s + ω) (yaw);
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

import enum
import math
from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from qsconfig import SchemaError


@dataclass(frozen=True, slots=True, kw_only=True)
class AxisPoles:
    omega_rad_s: float | None = None
    zeta: float = 0.9
    poles: tuple[tuple[float, float], ...] | None = None
    coefficients: tuple[float, ...] | None = None
    # High-frequency roll-off (pole_matched only): the compensator gets ``rolloff`` extra
    # poles and a numerator still of the paper's order, so it falls off as 1/s^rolloff
    # beyond ``rolloff_rad_s``; the closed loop keeps the designed poles exactly and gains
    # ``rolloff`` more at −rolloff_rad_s. 0 is the paper's eq. 51 (bi-proper, C(∞) = k₃).
    rolloff: int = 0
    rolloff_rad_s: float = 60.0

    def __post_init__(self) -> None:
        if not 0 <= self.rolloff <= 3:
            raise ValueError(f"rolloff must be 0 … 3, got {self.rolloff}")
        if not self.rolloff_rad_s > 0.0:
            raise ValueError("rolloff_rad_s must be > 0")
        given = sum(x is not None for x in (self.omega_rad_s, self.poles, self.coefficients))
        if given != 1:
            raise ValueError("give exactly one of omega_rad_s, poles, coefficients")
        if self.omega_rad_s is not None and not self.omega_rad_s > 0.0:
            raise ValueError(f"omega_rad_s must be > 0, got {self.omega_rad_s}")


class Discretisation(enum.Enum):
    POLE_MATCHED = "pole_matched"  # default: sampled closed loop has exactly e^{p T}
    TUSTIN = "tustin"  # bilinear transform of C(s): for comparison (see the module docstring)
    ZOH = "zoh"  # ZOH equivalent of C(s): for comparison only


class AntiWindup(enum.Enum):
    """What the compensators do while a limit (tilt barrier, thrust range) clips the input.

    ``observer`` (default, not in the paper): the observer form of anti-windup for a
    polynomial controller (Åström & Wittenmark, *Computer-Controlled Systems*, §9.4): the
    compensator state is corrected by L (w_applied − w), w = C x + D e its output, with L
    placing the eigenvalues of A − L C at ``anti_windup_rad_s``. Unsaturated, w_applied = w
    and the loop is exactly eq. 51 (the designed poles); saturated, the state tracks what the
    vehicle really received, along stable fast dynamics, instead of running on an input
    the vehicle never got. ``freeze``: the state stops while a limit acts — which also stops
    the compensator's derivative reconstruction (the GPI has no velocity feedback, its
    damping lives in those states): a clip of a few ms leaves a stale, undamped output.
    ``none``: eq. 51 as is."""

    OBSERVER = "observer"
    FREEZE = "freeze"
    NONE = "none"


class Derivatives(enum.Enum):
    """Where the x, y, z loops get the derivatives of the position error.

    ``reconstructed`` (default, the paper's): eq. 51 acting on the position error alone; the
    compensator rebuilds ė, ë, e⃛ from it (its integral reconstructors).

    ``estimated`` (not in the paper; the ``gps`` preset's): GPI with estimated-state injection.
    On GPS the estimator already fuses the 10 Hz fixes with the IMU into a 250 Hz position
    *and velocity*; reconstructing ė from that position by a 7th-order loop differentiates its
    10 Hz correction steps, so the loop had to be slowed to 3 rad/s, where it followed its own
    estimate to 18 cm (PID, fed the same velocity: 5.6 cm). Here the lower-order terms are
    injected: e and ė from the fused position and velocity (the KF filters the fix noise,
    not the loop bandwidth), ë and e⃛ from the flat outputs' model with the controller's own
    dynamic-extension states (p̈ = g e₃ − (u/m) R e₃ − (D/m) ṗ, p⃛ likewise from u̇ and the
    body rates: no differentiation, as the governor's anchor). One integral of e is kept as
    the GPI's disturbance reconstructor (constant wind, drag the model gets wrong, a weak
    rotor), so each axis is Υ = y*⁽⁴⁾ − (k₃ e⃛ + k₂ ë + k₁ ė + k₀ e + k₋₁ ∫e), which on the
    chain y⁽⁴⁾ = Υ closes s⁵ + k₃s⁴ + k₂s³ + k₁s² + k₀s + k₋₁ — the axis's 5 poles
    (``omega_rad_s``: (s² + 2ζωs + ω²)²(s + ω)). Discretised by pole placement on the sampled
    chain (δ form, Ackermann), so the sampled loop has exactly e^{pT}. While a limit acts the
    integral stops (the damping lives in the measured states, so freezing loses none)."""

    RECONSTRUCTED = "reconstructed"
    ESTIMATED = "estimated"


@dataclass(frozen=True, slots=True, kw_only=True)
class InjectedGains:
    """State-feedback gains of ``Derivatives.ESTIMATED`` for one axis, on (∫e, e, ė, ë, e⃛):
    Υ = y*⁽⁴⁾ − Σ kᵢ xᵢ, the integral advanced as ∫e⁺ = ∫e + T e."""

    k: tuple[float, float, float, float, float]
    poles: tuple[complex, ...]  # designed continuous closed-loop poles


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


class PositionFeedback(enum.Enum):
    RAW = "raw"  # the paper's: the latest position fix as the sensor delivered it
    FILTERED = "filtered"  # ablation only: the estimator's fused position (not the paper's GPI)


@dataclass(frozen=True, slots=True, kw_only=True)
class GpiConfig:
    """The ``controller_profile:`` mapping of a scenario flown with ``controller: gpi``."""

    x: AxisPoles = field(default_factory=lambda: AxisPoles(omega_rad_s=6.0, rolloff=1, rolloff_rad_s=40.0))
    y: AxisPoles = field(default_factory=lambda: AxisPoles(omega_rad_s=6.0, rolloff=1, rolloff_rad_s=40.0))
    z: AxisPoles = field(default_factory=lambda: AxisPoles(omega_rad_s=6.0, rolloff=1, rolloff_rad_s=40.0))
    yaw: AxisPoles = field(default_factory=lambda: AxisPoles(omega_rad_s=4.0))
    discretisation: Discretisation = Discretisation.POLE_MATCHED
    # Inner body-rate loop realising the commanded angular acceleration (rad/s); 0 feeds the
    # Euler accelerations straight through the inverse inertia (the paper's plain form).
    rate_loop_rad_s: float = 40.0
    # The rate loop's reference ω_ref = ∫ω̇* stays within this of the measured body rate
    # (rad/s; not in the paper): on the ground, which holds the attitude, ∫ω̇* reached
    # 60 rad/s in 1.75 s, the torque demand 60 N·m, and the saturated allocation left half
    # the collective thrust — a vehicle at full commanded thrust that never lifted off.
    rate_ref_band_rad_s: float = 1.0
    # Tilt limit (rad); None: the vehicle model's max_tilt_rad.
    max_tilt_rad: float | None = None
    # Bandwidth of the tilt barrier that brakes the Euler angles before the limit (rad/s).
    tilt_barrier_rad_s: float = 8.0
    thrust_min_frac_weight: float = 0.1  # lower thrust limit and N's u-guard, × weight
    thrust_max_frac: float = 0.9  # upper thrust limit, × the rotors' total (torque headroom)
    singular_guard_rad: float = 1.3  # |φ|, |θ| beyond this: floors in N⁻¹ and W⁻¹
    spool_up_s: float = 1.0  # engaged below half the weight on the ground: ramp up first
    spool_frac_weight: float = 0.95  # … to this × m·g (below 1: a model heavier than the
    #                                    vehicle must not lift it off before the GPI engages)
    ground_clearance_m: float = 0.3  # above this height (−z from home) "on the ground" is false
    # Reference governor. A 7th-order loop tuned for tracking commands snap ∝ k₃·e (k₃ ≈ 10⁵
    # at 6 rad/s): a metre of error asks for far more than the thrust and tilt limits give,
    # and the saturated loop diverges. So at engagement, and whenever the position error
    # exceeds ``reanchor_error_m``, the controller tracks y* + δ instead, with δ starting at
    # the vehicle's offset (position, velocity, acceleration, jerk) and decaying as
    # δ⁽⁴⁾ = −(4ωδ⃛ + 6ω²δ̈ + 4ω³δ̇ + ω⁴δ), ω = ``governor_rad_s``: a C⁴ way back that the
    # limits can follow. None: never re-anchor (engagement still anchors).
    reanchor_error_m: float | None = 0.5
    # No re-anchoring sooner than this after the last anchor: with noisy fixes an error above
    # the threshold may be noise, and re-anchoring on every sample would make the governed
    # reference follow the noise instead of the mission.
    reanchor_holdoff_s: float = 2.0
    # 5 rad/s: at 1.2 a figure eight entered at 2.2 m/s from a hover peaked at 2.6 m of error
    # (1.1 m at 3, 0.87 m at 5); a take-off into a 4.9 m step in wind: 16 cm RMS at 3, 5 cm
    # at 5 (PID 2.4 cm).
    governor_rad_s: float = 5.0
    # The offset is two C⁴ parts: (position, velocity, 0, 0) returning at ``governor_rad_s``
    # and (0, 0, acceleration, jerk) dying out at this faster rate. The anchored acceleration
    # and jerk are the previous controller's momentary attitude motion (a hover wobble of a
    # few degrees at ~1 Hz is 1 m/s² and 7 m/s³) and, for the acceleration, a model that
    # knows no drag; carried along the slow (s + 1.2)⁴, 1 m/s³ of jerk becomes 0.13 m of
    # reference excursion and 1 m/s² becomes 0.63 m. None: one rate for all four.
    governor_fast_rad_s: float | None = 6.0
    position_feedback: PositionFeedback = PositionFeedback.RAW
    # ė, ë, e⃛ rebuilt by eq. 51 (the paper) or injected from the estimate and the model
    # (``estimated``, the gps preset's; needs ``position_feedback: filtered``), see Derivatives.
    derivatives: Derivatives = Derivatives.RECONSTRUCTED
    # With ``derivatives: estimated`` and engaged from the ground: the x, y loops act only
    # once the estimate has climbed this far (m), then re-anchor (not in the paper). On the
    # ground the estimator's velocity is off by 0.1–0.25 m/s on GPS (s11_35); k₁ ė asked for
    # 20–40 rad/s² of tilt acceleration the ground does not let happen, the torque demands
    # saturated the allocation and the vehicle sat at full thrust for 25 s (8.9 m RMS).
    # None: the x, y loops act from engagement.
    lift_off_m: float | None = 0.15
    # Saturation-aware integration of the compensators (see AntiWindup) and the rate of the
    # observer form's saturated dynamics (rad/s, all poles of A − L C there).
    anti_windup: AntiWindup = AntiWindup.OBSERVER
    # Fix scheduling (not in the paper): these gains and the raw-fix feedback are for
    # motion-capture fixes; fed GPS-grade fixes (10 Hz, 0.5 m noise) they command snap ∝
    # k₃·noise and the vehicle falls. With ``fix_schedule`` the controller flies the ``gps``
    # preset (fused position and velocity injected, 4 rad/s, drag fed forward) until the fixes come
    # at least every ``fast_fix_interval_s``, then this profile. A profile naming a preset
    # is flown as given (the daemon's choice on GPS).
    fix_schedule: bool = True
    fast_fix_interval_s: float = 0.03
    anti_windup_rad_s: float = 20.0
    # Lead the collective thrust by the model's rotor time constant: u + τ u̇ (exact inverse
    # of a first-order lag, with u̇ from the dynamic extension).
    motor_lag_lead: bool = True
    # The same for the torques, by the difference of the torque command (our own output, not
    # a measurement). Off by default: its gain τ/T (15–25 at 30–50 ms rotors) turns fix noise
    # into torque demands that saturate the allocation, which then cuts the collective thrust
    # (a vehicle on the ground at full commanded thrust that does not lift off). Envelope
    # samples with it on: a take-off into a step never leaves the ground (4.46 m RMS; off
    # 0.086 m), a waypoint run in 3 m/s wind crashes (off 0.076 m).
    torque_lag_lead: bool = False
    # Align the reference with the position fix: compare the fix with y* at its timestamp.
    align_reference_to_fix: bool = True
    # Linear drag the feed-forward knows, N·s/m per NED axis (not in the paper, whose model
    # has none). With m p̈ = F − m g e₃ − D (ṗ − w) and a steady wind w, F̈/m = p⁽⁴⁾ + (D/m) p⃛:
    # the snap fed forward gets (D/m) y*⃛, independent of the wind. Without it the drag is a
    # disturbance the compensators reject only after an error builds (e ≈ (k₄/k₀) d̈).
    # None (default): the vehicle model's linear drag (``drag_ned_feedforward``); at 3.2 m/s
    # on the Iris it is 1.8 N, which a loop at 6 rad/s rejects only after ≈ 7 cm of error.
    drag_ned_n_s_m: tuple[float, float, float] | None = None

    def __post_init__(self) -> None:
        if self.reanchor_error_m is not None and not self.reanchor_error_m > 0.0:
            raise ValueError("reanchor_error_m must be > 0 (or null)")
        if self.reanchor_holdoff_s < 0.0:
            raise ValueError("reanchor_holdoff_s must be ≥ 0")
        if not self.governor_rad_s > 0.0:
            raise ValueError("governor_rad_s must be > 0")
        if self.governor_fast_rad_s is not None and not self.governor_fast_rad_s > 0.0:
            raise ValueError("governor_fast_rad_s must be > 0 (or null)")
        if not self.rate_ref_band_rad_s > 0.0:
            raise ValueError("rate_ref_band_rad_s must be > 0")
        if self.rate_loop_rad_s < 0.0:
            raise ValueError("rate_loop_rad_s must be ≥ 0")
        if self.max_tilt_rad is not None and not 0.0 < self.max_tilt_rad < 1.4:
            raise ValueError("max_tilt_rad must be in (0, 1.4)")
        if not self.tilt_barrier_rad_s > 0.0:
            raise ValueError("tilt_barrier_rad_s must be > 0")
        if not 0.0 < self.thrust_min_frac_weight < 1.0:
            raise ValueError("thrust_min_frac_weight must be in (0, 1)")
        if not 0.0 < self.thrust_max_frac <= 1.0:
            raise ValueError("thrust_max_frac must be in (0, 1]")
        if not 0.5 < self.singular_guard_rad < math.pi / 2:
            raise ValueError("singular_guard_rad must be in (0.5, π/2)")
        if not 0.5 <= self.spool_frac_weight <= 1.0:
            raise ValueError("spool_frac_weight must be in [0.5, 1]")
        if not self.spool_up_s > 0.0:
            raise ValueError("spool_up_s must be > 0")
        if self.drag_ned_n_s_m is not None and min(self.drag_ned_n_s_m) < 0.0:
            raise ValueError("drag_ned_n_s_m must be ≥ 0")
        if not self.fast_fix_interval_s > 0.0:
            raise ValueError("fast_fix_interval_s must be > 0")
        if not self.anti_windup_rad_s > 0.0:
            raise ValueError("anti_windup_rad_s must be > 0")
        if self.lift_off_m is not None and not self.lift_off_m > 0.0:
            raise ValueError("lift_off_m must be > 0 (or null)")
        if self.derivatives is Derivatives.ESTIMATED and self.position_feedback is not PositionFeedback.FILTERED:
            raise ValueError("derivatives: estimated needs position_feedback: filtered (e and ė from the same estimate)")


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


def governor_transition(omega_rad_s: float, dt_s: float) -> tuple[tuple[float, ...], ...]:
    """Φ = exp(A T) of the governor's δ⁽⁴⁾ = −(s + ω)⁴-companion dynamics, states (δ, δ̇, δ̈, δ⃛)."""
    from scipy.linalg import expm

    w = omega_rad_s
    a = np.zeros((4, 4))
    a[0, 1] = a[1, 2] = a[2, 3] = 1.0
    a[3] = (-(w**4), -4.0 * w**3, -6.0 * w**2, -4.0 * w)
    return tuple(tuple(float(v) for v in row) for row in expm(a * dt_s))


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
        pair = np.array([1.0, 2.0 * z * w, w * w])
        poly = np.array([1.0])
        for _ in range((order - 1) // 2):
            poly = np.polymul(poly, pair)
        poly = np.polymul(poly, [1.0, w])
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
        aw, bw, cw, dw = signal.tf2ss(wnum, wden)
        m += axis.rolloff
    else:
        a, b, c, d = signal.tf2ss(num, den)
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
    num_p, _ = signal.ss2tf(ap, bp, cc, np.zeros((1, 1)))
    num_p = np.real(num_p[0])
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
