"""How much of the estimator's error each controller passes on to the true position, on GPS.

On GPS both GPI (``preset: gps``, ``derivatives: estimated``) and the PID close their outer
loops on the estimator's fused position and velocity, so an estimate error n (position, with
its velocity ṅ) becomes a true error x = −T(s) n, T the loop's complementary sensitivity. This
prints |T(jω)| of one horizontal axis (x, pitch) on the linearised model for both, and the
acceleration-disturbance response |x/d| (wind force per unit mass), at the frequencies where
the envelope's GPS error lies (65–70 % of its power below 0.3 Hz).

Linear model (small angles, hover, x⁽²⁾ = g θ), rotors a first-order lag τ on the torque:
- PID (pid_config defaults): a = −[(K_v + K_i/s)(K_p + s) + K_d s² F(s)] x̂, F the 10 Hz
  low-pass of the differenced velocity; attitude P 8/s, rate PID 25/s, 15/s², D 0.25 (the
  D on the 40 Hz low-passed angular acceleration).
- GPI: Υ = −[(k₋₁/s + k₀ + k₁ s) x̂ + k₂ ë + k₃ e⃛], ë, e⃛ from the model's attitude and rate
  (the true ones: a wind force is in x⁽²⁾ but not in them), the snap realised through the
  rate loop (25 rad/s on ∫ω̇*) and the rotor lag: s q = ω̇* (s + 25)/(τ s² + s + 25).

    python bench/gps_loop_response.py [--tau 0.03] [--omega 4 --inner 5.5 --zeta 0.9 --real 1] [--rate-loop 10]

It also prints the loop's least-damped pole with the rotor lag: the attitude mode (k₃, k₂
with the rate loop and the rotors' lag, 4-6 Hz), which the design does not place. Its damping
falls with the rate loop's gain and with real_scale: at 25 rad/s, ρ 2 and 38 ms rotors ζ 0.09,
the mode the envelope's GPS row 759 rang on until the allocation saturated (see the gps preset).

(the values as designed: the rotor-lag caps of inner_capped are not applied here.)
"""

from __future__ import annotations

import argparse

import numpy as np

from quadsitl.control.gpi.config import AxisPoles
from quadsitl.control.gpi.design import design_injected
from quadsitl.control.pid_config import PidConfig

G = 9.81
DT_S = 0.002
FREQS_HZ = (0.05, 0.1, 0.15, 0.2, 0.25, 0.3, 0.4, 0.6, 0.8, 1.0, 1.5)
BAND_HZ = (0.15, 0.3)


def pid_loop(s: np.ndarray, tau_s: float) -> tuple[np.ndarray, np.ndarray]:
    """(T, x/d) of the PID's x axis at the complex frequencies s."""
    c = PidConfig()
    f_acc = 1.0 / (1.0 + s / (2 * np.pi * c.acc_d_cutoff_hz))
    f_rate = 1.0 / (1.0 + s / (2 * np.pi * c.rate_d_cutoff_hz))
    outer = (c.vel_p_xy + c.vel_i_xy / s) * (c.pos_p_xy + s) + c.vel_d_xy * s * s * f_acc
    rate = c.rate_p_rp + c.rate_i_rp / s
    att = c.att_p_pitch * rate / (s * s * (tau_s * s + 1.0) + rate * (s + c.att_p_pitch) + c.rate_d_rp * s * s * f_rate)
    loop = att * outer
    return loop / (s * s + loop), 1.0 / (s * s + loop)


def gpi_loop(s: np.ndarray, tau_s: float, k: tuple[float, ...], rate_loop_rad_s: float = 25.0) -> tuple[np.ndarray, np.ndarray]:
    """(T, x/d) of GPI's injected x axis (gains k on ∫e, e, ė, ë, e⃛) at s."""
    ki, k0, k1, k2, k3 = k
    real = (s + rate_loop_rad_s) / (tau_s * s * s + s + rate_loop_rad_s)
    est = ki / s + k0 + k1 * s
    den = s**4 + real * (est + k2 * s * s + k3 * s**3)
    return real * est / den, (s * s + real * (k2 + k3 * s)) / den


def closed_loop_poles_gpi(tau_s: float, k: tuple[float, ...], rate_loop_rad_s: float = 25.0) -> np.ndarray:
    """Roots of the GPI loop's characteristic polynomial with the realisation lag."""
    ki, k0, k1, k2, k3 = k
    # s (τ s² + s + r) s⁴ + (s + r)(k₃ s⁴ + k₂ s³ + k₁ s² + k₀ s + kᵢ) = 0
    lhs = np.polymul([tau_s, 1.0, rate_loop_rad_s], [1.0, 0.0, 0.0, 0.0, 0.0, 0.0])
    rhs = np.polymul([1.0, rate_loop_rad_s], [k3, k2, k1, k0, ki])
    return np.roots(np.polyadd(lhs, rhs))


def report(label: str, t: np.ndarray, d: np.ndarray, band: np.ndarray) -> None:
    print(f"{label:<28}" + "".join(f"{abs(v):7.3f}" for v in t)
          + f" | band {np.mean(np.abs(t[band])):.3f} peak {np.max(np.abs(t)):.3f}"
          + f" | x/d@0.2Hz {abs(d[FREQS_HZ.index(0.2)]) * 1e3:.1f} mm per m/s²")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tau", type=float, default=0.03, help="rotor lag (s)")
    ap.add_argument("--omega", type=float, default=4.0)
    ap.add_argument("--inner", type=float, default=5.5)
    ap.add_argument("--zeta", type=float, default=0.9)
    ap.add_argument("--real", type=float, default=1.0, help="real_scale: the real pole at −real·ω")
    ap.add_argument("--rate-loop", type=float, default=25.0, help="rate_loop_rad_s")
    args = ap.parse_args()
    s = 2j * np.pi * np.asarray(FREQS_HZ)
    band = (np.asarray(FREQS_HZ) >= BAND_HZ[0]) & (np.asarray(FREQS_HZ) <= BAND_HZ[1])
    print(f"|T(j2πf)|, estimate error → true error, x axis, rotor lag τ = {args.tau * 1e3:.0f} ms")
    print(f"{'f (Hz)':<28}" + "".join(f"{f:7.2f}" for f in FREQS_HZ))
    t, d = pid_loop(s, args.tau)
    report("pid", t, d, band)
    inj = design_injected(AxisPoles(omega_rad_s=args.omega, inner_rad_s=args.inner, zeta=args.zeta, real_scale=args.real), DT_S, "x")
    t, d = gpi_loop(s, args.tau, inj.k, args.rate_loop)
    report(f"gpi ω {args.omega} ω_i {args.inner} ζ {args.zeta} ρ {args.real} r {args.rate_loop:g}", t, d, band)
    poles = closed_loop_poles_gpi(args.tau, inj.k, args.rate_loop)
    worst = max(poles, key=lambda r: r.real)
    ringing = min(poles, key=lambda r: -r.real / abs(r))
    print(f"gpi gains (∫e, e, ė, ë, e⃛): {', '.join(f'{v:.4g}' for v in inj.k)}; slowest-decaying pole with the lag {worst:.3g}; "
          f"least damped {ringing:.3g} (ζ {-ringing.real / abs(ringing):.2f}, {abs(ringing.imag) / (2 * np.pi):.1f} Hz)")


if __name__ == "__main__":
    main()
