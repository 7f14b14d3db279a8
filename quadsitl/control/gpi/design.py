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

Discretisation: each C(s) is realised in state space (controllable canonical form) and
discretised by the bilinear (Tustin) transform at the controller period,
x⁺ = A_d x + B_d e, v = C_d x + D_d e. Tustin maps the stable s-half-plane into the unit disc
for any period, where a ZOH equivalent of a compensator with this much high-frequency gain
does not. Loading also checks that the discrete closed loop with the sampled plant (a chain
of integrators held over the period) is stable, so a bandwidth too high for the rate is
refused at load time rather than found in flight.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field

import numpy as np
from scipy import signal

from firmware_sim.schema import SchemaError


@dataclass(frozen=True, slots=True, kw_only=True)
class AxisPoles:
    omega_rad_s: float | None = None
    zeta: float = 0.9
    poles: tuple[tuple[float, float], ...] | None = None
    coefficients: tuple[float, ...] | None = None

    def __post_init__(self) -> None:
        given = sum(x is not None for x in (self.omega_rad_s, self.poles, self.coefficients))
        if given != 1:
            raise ValueError("give exactly one of omega_rad_s, poles, coefficients")
        if self.omega_rad_s is not None and not self.omega_rad_s > 0.0:
            raise ValueError(f"omega_rad_s must be > 0, got {self.omega_rad_s}")


class Discretisation(enum.Enum):
    TUSTIN = "tustin"
    ZOH = "zoh"  # for comparison only: see the module docstring


@dataclass(frozen=True, slots=True, kw_only=True)
class GpiConfig:
    """The ``controller_profile:`` mapping of a scenario flown with ``controller: gpi``."""

    x: AxisPoles = field(default_factory=lambda: AxisPoles(omega_rad_s=3.0))
    y: AxisPoles = field(default_factory=lambda: AxisPoles(omega_rad_s=3.0))
    z: AxisPoles = field(default_factory=lambda: AxisPoles(omega_rad_s=3.0))
    yaw: AxisPoles = field(default_factory=lambda: AxisPoles(omega_rad_s=4.0))
    discretisation: Discretisation = Discretisation.TUSTIN
    # Inner body-rate loop realising the commanded angular acceleration (rad/s); 0 feeds the
    # Euler accelerations straight through the inverse inertia (the paper's plain form).
    rate_loop_rad_s: float = 40.0
    # Tilt limit (rad); None: the vehicle model's max_tilt_rad.
    max_tilt_rad: float | None = None
    # Bandwidth of the tilt barrier that brakes the Euler angles before the limit (rad/s).
    tilt_barrier_rad_s: float = 8.0
    thrust_min_frac_weight: float = 0.1  # lower thrust limit and N's u-guard, × weight
    thrust_max_frac: float = 0.9  # upper thrust limit, × the rotors' total (torque headroom)
    singular_guard_rad: float = 1.3  # |φ|, |θ| beyond this: floors in N⁻¹ and W⁻¹
    spool_up_s: float = 1.0  # engaged below half the weight: ramp thrust to m·g first
    # Align the reference with the position fix: compare the fix with y* at its timestamp.
    align_reference_to_fix: bool = True

    def __post_init__(self) -> None:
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
        if not self.spool_up_s > 0.0:
            raise ValueError("spool_up_s must be > 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class DiscreteCompensator:
    """x⁺ = A x + B e, v = C x + D e (n = 3 for x, y, z; 1 for ψ), plain floats."""

    a: tuple[tuple[float, ...], ...]
    b: tuple[float, ...]
    c: tuple[float, ...]
    d: float
    k: tuple[float, ...]  # the paper's gains, k_{n-1} … k_0 (= characteristic coefficients)
    poles: tuple[complex, ...]  # designed continuous closed-loop poles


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


def design_axis(axis: AxisPoles, order: int, dt_s: float, method: Discretisation, path: str) -> DiscreteCompensator:
    """Gains of eq. 51 (order 7) or of the yaw block (order 3), discretised."""
    poly, roots = characteristic(axis, order, path)
    k = poly[1:]  # k_{order-1} … k_0
    m = (order - 1) // 2  # compensator order: 3 (translation) or 1 (yaw)
    den = np.concatenate(([1.0], k[:m]))  # s^m + k6 s² + k5 s + k4  (yaw: s + k2)
    num = k[m:]  # k3 s³ + … + k0                                     (yaw: k1 s + k0)
    a, b, c, d = signal.tf2ss(num, den)
    ad, bd, cd, dd, _ = signal.cont2discrete((a, b, c, d), dt_s, method="bilinear" if method is Discretisation.TUSTIN else "zoh")
    comp = DiscreteCompensator(
        a=tuple(tuple(float(v) for v in row) for row in ad),
        b=tuple(float(v) for v in bd[:, 0]),
        c=tuple(float(v) for v in cd[0]),
        d=float(dd[0, 0]),
        k=tuple(float(v) for v in k),
        poles=tuple(complex(r) for r in roots),
    )
    rho = max(abs(np.linalg.eigvals(sampled_closed_loop(comp, (order + 1) // 2, dt_s))))
    if not rho < 1.0:
        raise SchemaError(path, f"poles too fast for the controller period {dt_s * 1e3:.3g} ms: the sampled closed loop is unstable (spectral radius {rho:.4f})")
    return comp


def sampled_closed_loop(comp: DiscreteCompensator, plant_order: int, dt_s: float) -> np.ndarray:
    """State matrix of the discrete loop: chain of ``plant_order`` integrators with its input
    held over the period (ZOH), fed by v = y*⁽ⁿ⁾ − (C x + D e), e = y (reference zero)."""
    n = plant_order
    ac = np.diag(np.ones(n - 1), 1)  # states (y, ẏ, …)
    bc = np.zeros((n, 1))
    bc[-1, 0] = 1.0
    cc = np.zeros((1, n))
    cc[0, 0] = 1.0
    ap, bp, _, _, _ = signal.cont2discrete((ac, bc, cc, np.zeros((1, 1))), dt_s, method="zoh")
    a = np.array(comp.a)
    b = np.array(comp.b).reshape(-1, 1)
    c = np.array(comp.c).reshape(1, -1)
    d = comp.d
    # plant input v = −(C x + D y)
    top = np.hstack((ap - bp @ (d * cc), -bp @ c))
    bottom = np.hstack((b @ cc, a))
    return np.vstack((top, bottom))
