"""TFL controller profile (poles, guards) and the gains computed from it at load time.

Auxiliary controllers (paper eqs. 18–20) as pole placements on the chains of integrators
the feedback (17) leaves: ξⱼ⁽⁴⁾ = v_ξⱼ (j = 1, 2), η₁⁽⁴⁾ = v_η₁, π₂⁽²⁾ = v_η₂. With one pole
more than the chain length, the chain gets integral action on its lowest error (∫ξ: the
paper's (18) has none, and a 1 % mass error then leaves a constant offset).

Gains: the characteristic polynomial ∏(s − pᵢ) = sⁿ + a_{n−1}sⁿ⁻¹ + … + a₀ gives
v = −(a₀ e₀ + … + a_{n−1} e_{n−1}) with e the error chain (integral first if present).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np


@dataclass(frozen=True, slots=True, kw_only=True)
class TflConfig:
    # 4 poles: eq. 18 as in the paper; 5: with ∫ξ (default). Sized for a real airframe (the
    # former −0.8 … −2.4 suit the paper's 1 kg m² vehicle and left 10–15 cm on clean iris
    # paths): what the model and the observer miss moves the vehicle ∝ 1/|p|². The bound is
    # rotor lag: the jerk gain is the poles' sum (22.5/s here); at 26/s, 58 ms rotors and GPS
    # gave a 12 Hz roll/yaw oscillation into rotor saturation and a crash.
    transverse_poles: tuple[float, ...] = (-4.0, -4.5, -5.0, -5.5, -2.5)
    point_poles: tuple[float, ...] = (-0.8, -1.0, -1.2, -1.4)  # η₁ → s_ref (4 or 5 poles)
    # ṡ → v_ref (3, or 4 with ∫(ṡ − v_ref)). A rotor losing 14 % thrust is a torque, i.e. a
    # snap disturbance d on every chain: the speed error is ≈ d/a₁; with the former (−1.5 …
    # −2.5, −1.0) (a₁ = 19) the speed ran from 1.9 to 4.5 m/s, the centripetal demand saturated
    # the rotors and the iris tipped over; these (a₁ = 115) fly it at 2.0 cm transverse RMS.
    speed_poles: tuple[float, ...] = (-3.0, -3.5, -4.0, -2.0)
    accel_poles: tuple[float, ...] = (-1.5, -2.0)  # s̈ → a_ref (2 or 3)
    yaw_poles: tuple[float, ...] = (-2.0, -2.5, -1.0)  # π₂ → 0 (2, or 3 with ∫π₂)
    # Along-path reference prefilter (s + w)ⁿ, n the chain length: steps in the commanded
    # point / speed / acceleration become smooth references with fed-forward derivatives
    # (a raw step would ask for a torque step, and negative rotor thrusts). 0: none (paper).
    motion_filter_rad_s: float = 1.2
    # Transverse entry reference (not the paper's): (18) acts on ξ − ξ*, with ξ* seeded at the
    # vehicle's offset on engaging and brought to 0 by (s + w)⁴ (derivatives fed forward). A vehicle
    # up to 2 m off then approaches at the filter's pace while the error loop keeps the designed
    # poles; w = 0: none (the paper: the full linear gain on the whole offset). 2.5/s: a 2 m
    # offset is 3 mm at 5 s (peak approach ≈ 1.1 m/s, 3.7 m/s²); at the former 1.2/s it was still
    # 0.3 m there, which was most of TFL's error on the clean campaign (paths_clean: median
    # transverse RMS 1.6 cm, the PID 1.0 cm; 0.3–0.5 mm at 2.5/s on its worst three rows).
    entry_filter_rad_s: float = 2.5
    # Entry reference kept across a hold for a lost fix (not the paper's, which has no
    # estimator): see ``TflController.step``. False: re-seeded at the offset on re-entry.
    entry_kept_on_fix_loss: bool = True
    # The position error fed to (18) is clipped to this (a gust or a fix jump far off asks no
    # more than the clip's worth of tilt); ∫ξ keeps integrating the clipped error, so a steady
    # disturbance that pushed the vehicle past it is still cancelled.
    transverse_clip_m: float = 1.0
    tube_radius_m: float = 10.0  # projection is trusted within this distance of the path
    engage_max_dist_m: float = 5.0  # CANNOT_ENGAGE farther than this from the path
    engage_max_tilt_rad: float = 0.6
    singular_tilt_rad: float = 1.2  # DEGRADED (attitude hold) beyond this tilt (D → singular at 90°)
    min_thrust_frac: float = 0.15  # ζ₁ ≥ this × weight (D ∝ ζ₁², singular at zero thrust)
    max_thrust_frac: float = 0.95  # ζ₁ ≤ this × the sum of rotor maxima
    rotor_lag_compensation: bool = True  # command ζ₁ + τ_rotor ζ₂ so lagged rotors deliver ζ₁
    # Drag in the model (not the paper's, whose model has none): the vehicle model's linear body
    # drag K = c/m enters p̈ = g e₃ − (T/m) b₃ − R K Rᵀ v, so the jets and D (``outputs``) are
    # exact for it. Without it the drag (0.6 m/s² at 1.5 m/s on the iris) is an unmodelled
    # acceleration whose transverse jerk 2κvȧ changes with the curvature: ∫ξ cannot follow it,
    # 14 cm RMS on a tilted ellipse (3.2 cm with it, the same poles; 2.9 cm with the simulator's
    # drag off). Ground velocity stands for the air-relative
    # one: a steady wind then leaves a near-constant R K Rᵀ w, which ∫ξ cancels.
    drag_model: bool = True
    # Disturbance observer (not the paper's): an extended-state observer on the estimated
    # velocity, v̂̇ = a_model + d̂ + 2w(v − v̂), d̂̇ = w²(v − v̂) (both poles at −w), estimates the
    # NED acceleration the model misses — wind drag, a weak rotor, a mass error — and the jets
    # carry it (p̈ = a_model + d̂), so (17) cancels it in every output at once. ∫ξ and ∫η alone
    # see it in the path frame, where a steady wind turns with the heading: on a circle or an
    # ellipse it is a disturbance at the lap frequency they cannot follow: on a 12 m ellipse in
    # 3 m/s wind head/tail drag swung the along-path speed 0.5–4.4 m/s, transverse RMS 6.1 cm
    # (1.1 cm with it); on a 7.7 m ellipse in 4.6 m/s wind on GPS, speed ran to 6 m/s, the
    # centripetal demand saturated the rotors and the iris tipped over (12.6 cm, no crash,
    # with it). 0: off (the paper). 10/s (formerly 5): a gust is a disturbance that changes in
    # about a second, which a 5/s observer follows late (envelope row 1085, a 2.7 m/s gust on
    # motion capture: 5–6 cm transverse for 2 s, the PID 1.4–2.8 cm). 15/s (formerly 10): over
    # the envelope's 250 motion-capture path samples median ratio to the PID 0.74 → 0.68,
    # wins 76 → 85 %, 0 crashes, no flight more than 1.35× worse. On GPS 15/s alone flew one
    # flight 2.1× worse (row 1833, a 0.65 s fix dropout in 4.6 m/s wind: 0.078 → 0.162 m RMS):
    # the ``gps`` preset holds the observer through a dropout (``observer_fix_hold_s``).
    disturbance_observer_rad_s: float = 15.0
    # Observer held through a position-fix dropout (not the paper's, which has no estimator;
    # the ``gps`` preset's): while the newest fix is older than ``observer_fix_gap_s`` the
    # estimate dead-reckons, and on GPS its velocity drifts with the accelerometer's bias and
    # the attitude error: a ramp the observer learns as a push; when the fix returns, the
    # estimator's correction steps the velocity back, which it reads as a push again (d̂ moves
    # by ~w·Δv). Both are the estimate's, not accelerations the model misses. Held, d̂ is kept
    # and v̂ restarted at the estimate every step (the drift and the correction pass through
    # v̂), through the dropout and for ``observer_fix_hold_s`` after the first fix that comes
    # more than ``observer_fix_gap_s`` after the one before (the controller knows the fix's
    # time from the estimate, ``StateEstimate.pos_meas_t_us``). Row 1833 at 15/s (GPS, a 0.65 s
    # dropout in 4.6 m/s wind): 0.162 m RMS unheld, 0.150 held after the fix only, 0.077 held
    # through (10/s unheld: 0.078). Not on motion capture, where the dead-reckoned estimate is
    # good and holding d̂ loses the wind it follows: rows 1083 / 1091 (0.33 s dropouts in 4.3 /
    # 5.9 m/s wind) 7.5 / 10.0 mm unheld, 13.0 / 15.3 mm held (first 55 motion-capture
    # samples: wins 89 → 80 %). 0 (either): no hold (the default).
    observer_fix_gap_s: float = 0.3
    observer_fix_hold_s: float = 0.0
    # False: held only after the fix returns, not while the estimate dead-reckons
    observer_held_dead_reckoning: bool = True
    disturbance_limit_m_s2: float = 5.0  # |d̂| per axis clamp (6 m/s wind on the iris: ~3 m/s²)
    # Observer seeded at the trim (not the paper's): on engaging in the air, d̂ starts at the
    # acceleration that makes the vehicle's present thrust and attitude an equilibrium (d̂ =
    # −a_model), not at 0. A vehicle handed over trimmed into a steady wind (tilted 15–20° at
    # 5–6 m/s) otherwise shows (17) a phantom 3 m/s² transverse acceleration for the observer's
    # first ~0.5 s; the snap that levels it saturated the rotors and the campaign's iris rolled
    # over in its first 1–5 s (11 of 17 envelope crashes). False: start at d̂ = 0.
    observer_seed_at_trim: bool = True
    # Nested saturation of the auxiliary controllers (not the paper's; Teel's bounded
    # cascade): (18)–(20) rewritten as v = −k_{n−1}(e_{n−1} − r_{n−1}), rᵢ = −(kᵢ₋₁/kᵢ)(eᵢ₋₁ −
    # rᵢ₋₁), the same law with the same poles while no rᵢ is limited, with the commanded error
    # of each derivative clipped: speed, acceleration and jerk of the transverse offset and of
    # the along-path motion, the yaw-rate error. The linear law asks 1550 m/s⁴ of snap per metre
    # of transverse error, the iris's rotors give ~400 (less with a weak rotor): a GPS fix
    # jumping 1–1.5 m after a dropout, or a start 115° off the commanded yaw (18 rad/s² asked,
    # ~7 available) left the rotor-limit scaling nothing (scale 0: no feedback, the body kept
    # turning) and the iris rolled over. Clipped, a large error gives a bounded approach and
    # rotation rate, and the loop stays inside the rotors' authority. 0: no clip at that level.
    # Acceleration 3 m/s² and jerk 10 m/s³, not 6 and 30: at 6 / 30 the recovery from a fix
    # dropout in wind was quicker (row 1411 of the 250-sample envelope: 6.7 → 3.8 cm
    # transverse RMS; first 60 path samples: motion capture p99 6.0 → 4.3 cm), but over all 250
    # GPS path samples three flights rolled over or hit the ground (rows 1761, 1829: tilt past
    # 90° at 3.3 s; 1873) that fly at 3 / 10 (0.079, 0.120, 0.135 m). The clips are what keeps
    # a large error inside the rotors' authority, so they stay where they were.
    nested_speed_limit_m_s: float = 1.0
    nested_accel_limit_m_s2: float = 3.0
    nested_jerk_limit_m_s3: float = 10.0
    nested_yaw_rate_limit_rad_s: float = 1.0
    # Integrator clamps, as the constant disturbance they may cancel: a steady acceleration
    # error of ``integral_accel_limit_m_s2`` needs ∫e = k_acc·a/k₀ (k_acc the gain on the
    # acceleration error of that chain), a yaw angular acceleration error of
    # ``integral_yaw_acc_limit_rad_s2`` needs ∫π₂ = α/k₀.
    integral_accel_limit_m_s2: float = 3.0
    # The same clamp with the disturbance observer on (not the paper's): d̂ carries the steady
    # wind, weak rotor and mass error, so the integrators only cancel what it misses, and a
    # wide clamp lets a transient wind them up: after a fix dropout in wind a 0.3–0.6 m error
    # for 1 s fills the 3 m/s² clamp (0.44 m s) and the recovery overshot 40 % (row 1411: 3.8 → 1.6 cm RMS, the PID
    # 1.0 cm, at 0.5). First 60 envelope path samples: motion capture median ratio to the PID
    # 0.92 → 0.89, GPS unchanged (1.05), no row more than 8 % worse. 0: ``integral_accel_limit_m_s2``.
    observer_integral_accel_limit_m_s2: float = 0.5
    integral_yaw_acc_limit_rad_s2: float = 2.0

    def __post_init__(self) -> None:
        chains = {"transverse_poles": (4, 5), "point_poles": (4, 5), "speed_poles": (3, 4),
                  "accel_poles": (2, 3), "yaw_poles": (2, 3)}
        for name, lengths in chains.items():
            poles = getattr(self, name)
            if len(poles) not in lengths:
                raise ValueError(f"{name}: needs {lengths[0]} poles (or {lengths[1]} with integral action)")
            if any(not p < 0.0 for p in poles):
                raise ValueError(f"{name}: poles must be negative real numbers")
        for name in ("transverse_clip_m", "tube_radius_m", "disturbance_limit_m_s2", "engage_max_dist_m", "integral_accel_limit_m_s2",
                     "integral_yaw_acc_limit_rad_s2"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name}: must be > 0")
        if not 0.0 < self.engage_max_tilt_rad < self.singular_tilt_rad < 0.5 * math.pi:
            raise ValueError("need 0 < engage_max_tilt_rad < singular_tilt_rad < π/2")
        for name in ("motion_filter_rad_s", "entry_filter_rad_s", "disturbance_observer_rad_s",
                     "observer_fix_gap_s", "observer_fix_hold_s",
                     "observer_integral_accel_limit_m_s2",
                     "nested_speed_limit_m_s", "nested_accel_limit_m_s2", "nested_jerk_limit_m_s3",
                     "nested_yaw_rate_limit_rad_s"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name}: must be ≥ 0")
        if not 0.0 < self.min_thrust_frac < 1.0:
            raise ValueError("min_thrust_frac must be in (0, 1)")
        if not 0.0 < self.max_thrust_frac <= 1.0:
            raise ValueError("max_thrust_frac must be in (0, 1]")


@dataclass(frozen=True, slots=True)
class ChainGains:
    """v = −Σ kᵢ eᵢ; ``integral`` says whether e₀ is the integral of the lowest error.

    ``ratio[i]`` = kᵢ₋₁/kᵢ (i ≥ 1), the nested form's gains (``nested_feedback``)."""

    k: tuple[float, ...]
    integral: bool
    integral_limit: float = 0.0  # |∫e| clamp (0 without integral action)
    ratio: tuple[float, ...] = ()


def nested_feedback(g: ChainGains, errs, limits) -> tuple[float, bool]:
    """v = −Σ kᵢ eᵢ in nested form, v = −k_{n−1}(e_{n−1} − r_{n−1}), rᵢ = −(kᵢ₋₁/kᵢ)(eᵢ₋₁ −
    rᵢ₋₁) (r₀ = 0), each command rᵢ clipped to ``limits[i]`` (0: none). Unclipped it is the
    linear law term by term (expand the nest: the coefficient of eᵢ is kᵢ). Returns (v, whether
    a clip was active). Plain floats: it runs every tick (``nested``, the kernel)."""
    return nested(g.k[-1], g.ratio, errs, 0, len(errs), limits)


def nested(k_top, ratio, errs, start, n, limits):
    """``nested_feedback`` on sequences (the kernel form): ``k_top`` = k_{n−1}, the errors
    ``errs[start:start + n]``."""
    inner = errs[start]
    clipped = False
    for i in range(1, n):
        r = -ratio[i] * inner
        lim = limits[i]
        if lim > 0.0 and (r > lim or r < -lim):
            r = lim if r > 0.0 else -lim
            clipped = True
        inner = errs[start + i] - r
    return -k_top * inner, clipped


def chain_gains(poles: tuple[float, ...], chain_len: int, acc_index: int | None = None,
                disturbance: float = 0.0) -> ChainGains:
    """Gains for a chain of ``chain_len`` integrators; ``acc_index``: which error of the chain
    (0 = lowest) is the acceleration, where a constant disturbance of size ``disturbance``
    acts (None: it acts on the chain's input) — sets the integrator clamp."""
    coeffs = np.real(np.poly(np.asarray(poles, dtype=float)))  # [1, a_{n-1}, ..., a_0]
    k = tuple(float(a) for a in coeffs[1:][::-1])  # a_0 .. a_{n-1}
    integral = len(poles) == chain_len + 1
    limit = 0.0
    if integral:
        k_acc = 1.0 if acc_index is None else k[acc_index + 1]
        limit = disturbance * k_acc / k[0]
    ratio = (0.0,) + tuple(k[i - 1] / k[i] for i in range(1, len(k)))
    return ChainGains(k=k, integral=integral, integral_limit=limit, ratio=ratio)
