"""The GPI controller's profile: the ``controller_profile:`` mapping of a scenario flown with
``controller: gpi`` (load time; the pole placement and discretisation are ``design.py``'s).

Each field not in the paper says so, with why; the README's GPI table lists them.
"""

from __future__ import annotations

import enum
import math
from dataclasses import dataclass, field, replace

from quadsitl.control.model import VehicleModel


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
    # Inner pair (``derivatives: estimated`` with ``omega_rad_s`` only; not in the paper): the
    # injected loop's 5 poles become (s² + 2ζωs + ω²)(s + ω)(s² + 2ζω_i s + ω_i²), ω_i this,
    # instead of (s² + 2ζωs + ω²)²(s + ω). The second pair is the one the two highest states
    # (ë, e⃛: the attitude and its rate, on z the thrust and its rate) settle on, as a cascade's
    # inner loop; from the model's u, u̇, attitude and rates, not the fixes, so a faster pair
    # stiffens the loop on its estimate without feeding GPS noise harder (at ω = 4 the loop
    # asked 8.3 m/s² per metre and 4.0 per m/s where the PID asks 15 and 6; GPS sample 18
    # followed its own estimate to 0.113 m, the PID to 0.070 m). Bounded by the unmodelled
    # torque lag: x, y at 7 rad/s crashed the envelope's 3.8 m/s circle on 46 ms rotors, at 10
    # most of the slow-rotor flights. None: ω (one pair twice, the former design). Capped at
    # ``inner_lag_product``/τ (τ the rotors' slower lag, the model's; never below ω): on the
    # envelope's 100 GPS samples x, y at 5.5 flew 69 rows > 2 % better, but a 1.15 m step on
    # 49 ms rotors 0.27 → 1.79 m and a velocity step on 46 ms 0.23 → 1.25 m (the torque
    # demands saturated the allocation, the collective sagged, the vehicle sank 3 m);
    # 5.5 rad/s × 36 ms = 0.2. 0: no cap.
    inner_rad_s: float | None = None
    inner_lag_product: float = 0.2
    # The real pole (``omega_rad_s`` only; not in the paper) at −``real_scale``·ω instead of
    # −ω. In the injected loop it is the integral's pole, and the zeros of the estimate's
    # path (k₋₁ + k₀ s + k₁ s²) follow it: the closed loop from the estimator's error to
    # the true error, T(s), peaks less in the 0.15–0.3 Hz band where the GPS estimate's error
    # lies, and a steady force is rejected harder (bench/gps_loop_response.py). Above 1
    # capped like ``inner_rad_s``, at ``real_lag_product``/τ (never below ω). The gps preset:
    # 2, with its rate loop at 15 rad/s (at 25 the attitude mode rang, see PRESETS).
    real_scale: float = 1.0
    real_lag_product: float = 0.3

    def __post_init__(self) -> None:
        if self.inner_lag_product < 0.0 or self.real_lag_product < 0.0:
            raise ValueError("inner_lag_product and real_lag_product must be ≥ 0")
        if self.inner_rad_s is not None and not (self.inner_rad_s > 0.0 and self.omega_rad_s is not None):
            raise ValueError("inner_rad_s must be > 0 and needs omega_rad_s")
        if not self.real_scale > 0.0:
            raise ValueError("real_scale must be > 0")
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
    # Euler accelerations straight through the inverse inertia (the paper's plain form). The
    # gps preset flies 15: with the injected loop's rate gain k₃ and the rotors' lag it forms
    # a 4–5 Hz attitude mode whose damping falls as this rises (see PRESETS).
    rate_loop_rad_s: float = 25.0
    # The rate loop's reference ω_ref = ∫ω̇* stays within this of the measured body rate
    # (rad/s; not in the paper): on the ground, which holds the attitude, ∫ω̇* reached
    # 60 rad/s in 1.75 s, the torque demand 60 N·m, and the saturated allocation left half
    # the collective thrust — a vehicle at full commanded thrust that never lifted off.
    rate_ref_band_rad_s: float = 1.0
    # Tilt limit (rad); None: the vehicle model's max_tilt_rad.
    max_tilt_rad: float | None = None
    # Bandwidth of the tilt barrier that brakes the Euler angles before the limit (rad/s):
    # θ̈ ≤ ω_b²(θ_max − θ) − 2ω_b θ̇, a critically damped approach. At 8 rad/s it braked far
    # short of the limit (at 20° and 2 rad/s it already asked −15 rad/s²), so GPI fought a
    # strong wind at 23–28° where the PID used 31–35°: engaged at a hover in 5.4 m/s wind the
    # wind carried it 0.6–1 m off and it caught up ~1 s later than the PID (envelope mocap
    # samples 42, 61, 242). 12: on the envelope's first 60 mocap samples GPI : PID median
    # 1.050 → 1.031, p90 0.465 → 0.392 m, 22 rows > 2 % better, 10 worse (at most 1.12×),
    # 0 crashes; 16 won more at the tail but lost on 17 rows. The gps preset keeps 8 (a GPS
    # circle flew 1.23× worse at 12).
    tilt_barrier_rad_s: float = 12.0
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
    # Adaptive return rate (not in the paper): at each anchor the position and velocity offset
    # returns at the fastest rate from ``governor_rad_s`` up to this (rad/s, on a 0.25 grid)
    # whose (s + ω)⁴ response keeps its peak acceleration within ``governor_acc_frac`` of the
    # tilt limit's g·tan(θ_max), less the reference's own horizontal acceleration, and its
    # peak jerk within ``governor_jerk_m_s3`` (see ReferenceGovernor.choose_rate). The error
    # is scored against y*, not y* + δ: at 5 rad/s a 0.8 m/s velocity-step entry leaves a
    # return of 0.22 m peak and 0.46 s; small offsets can come back faster within the limits,
    # large ones stay at ``governor_rad_s``. None: always ``governor_rad_s``.
    governor_max_rad_s: float | None = 10.0
    # The anchors in flight (a jump, a re-anchor; not engagement) take the acceleration offset
    # from the estimator's velocity, differenced and low-passed at this (Hz), instead of the
    # model's thrust vector (not in the paper). In wind the thrust's horizontal part holds the
    # vehicle against the drag; the model, which knows no wind, reads it as an acceleration,
    # and y* + δ then asked the vehicle to accelerate the wind's way, dropping its trim. On
    # the envelope's first 20 mocap samples: a helix started in 5.2 m/s wind 0.178 → 0.117 m
    # RMS (PID 0.117), median GPI : PID 1.10 → 1.04. None: the model's acceleration.
    anchor_acc_hz: float | None = 5.0
    governor_acc_frac: float = 0.8
    governor_jerk_m_s3: float = 50.0
    # … and the velocity offset's peak snap, 4|δ̇₀|ω³ at the anchor, within this fraction of
    # g × the tilt acceleration the rotors give from a hover (``tilt_acc_authority_rad_s2``;
    # the iris: 60 rad/s² in pitch, so 0.5 is 297 m/s⁴). Snap is the flat outputs' input: a
    # 0.9 m/s velocity-step entry returned at 8 rad/s asked for 1860 m/s⁴ at once (190 rad/s²
    # of pitch). The rotors could not give it, the vehicle lagged the governed reference while
    # the compensators' reconstructed derivatives assumed it followed, and it fell 0.3-0.45 m
    # behind the moving reference at level attitude (envelope row 257: 0.077 m RMS, PID
    # 0.028; 0.036 with this). A position offset's ω⁴|δ₀| is not bounded: the vehicle starts
    # at rest on a fixed target, and small steps returned faster fly better (a 0.6 m step
    # 0.076 m free, 0.090 bounded). Only with ``derivatives: reconstructed``: the injected
    # loop (the gps preset) measures ė and sees the lag; bounded there, 8 of the first 138
    # GPS samples' velocity steps flew 1-5 % worse. None: the snap unbounded.
    governor_snap_frac: float | None = 0.5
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
    # Stale-fix fallback (not in the paper): while the latest raw fix is older than this (s),
    # the feedback takes the estimator's fused position instead, which dead-reckons on the
    # IMU through a dropout; each change of source is bumpless through the governor (see
    # GpiController._switch_source). The raw fix alone, frozen, is compared with a reference
    # that moves on: on the envelope's mocap samples the median max error grew from 7 cm (no
    # dropout) to 1.7–3.7 m (0.2–1 s dropouts), with ground impacts. None: the raw fix
    # whatever its age.
    stale_fix_s: float | None = 0.05
    # Reference-jump anchoring (not in the paper): a step in y*'s velocity or acceleration
    # (a velocity-step entry, a waypoint corner) anchors the governor at once, so y* + δ is
    # continuous from the vehicle's state and returns along the governor's C⁴ response.
    # Without it the 7th-order loop first meets the jump as a growing error, re-anchoring
    # only at ``reanchor_error_m``, by which time the compensators are far out.
    jump_anchor: bool = True
    jump_vel_m_s: float = 0.05  # velocity change per tick beyond the acceleration's (m/s)
    jump_acc_m_s2: float = 0.5  # acceleration change per tick beyond the jerk's (m/s²)
    # position change per tick beyond the velocity's (m): a position step (the step kind, a
    # new setpoint) anchors at once too, also within ``reanchor_holdoff_s`` of the last anchor,
    # where the error check waits; None: position steps only through ``reanchor_error_m``
    jump_pos_m: float | None = 0.05
    anti_windup_rad_s: float = 20.0
    # Lead the collective thrust by the model's rotor time constant: u + τ u̇ (exact inverse
    # of a first-order lag, with u̇ from the dynamic extension).
    motor_lag_lead: bool = True
    # Lead by the slower of the rotors' spin-up and spin-down constants (not in the paper;
    # the simulator's rotors lag asymmetrically, ``time_constant_down_s``). Under-leading the
    # slow side costs more than over-leading the fast one: an envelope sample spinning up in
    # 18 ms and down in 58 ms flew with a 0.8 Hz vertical oscillation of 1.7 cm (thrust
    # ±0.8 N; PID 0.3 cm) led by 18 ms, 1.0 cm by 58 ms (4.0 → 3.6 cm RMS); leading each
    # direction by its own side's τ was worse where the spin-down is the faster (3.4 → 4.9 cm
    # on a 44 / 21 ms sample). False: the spin-up τ.
    motor_lag_slow_side: bool = True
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
        if self.governor_max_rad_s is not None and not self.governor_max_rad_s >= self.governor_rad_s:
            raise ValueError("governor_max_rad_s must be ≥ governor_rad_s (or null)")
        if self.anchor_acc_hz is not None and not self.anchor_acc_hz > 0.0:
            raise ValueError("anchor_acc_hz must be > 0 (or null)")
        if not 0.0 < self.governor_acc_frac <= 1.0:
            raise ValueError("governor_acc_frac must be in (0, 1]")
        if not self.governor_jerk_m_s3 > 0.0:
            raise ValueError("governor_jerk_m_s3 must be > 0")
        if self.governor_snap_frac is not None and not self.governor_snap_frac > 0.0:
            raise ValueError("governor_snap_frac must be > 0 (or null)")
        if self.jump_pos_m is not None and not self.jump_pos_m > 0.0:
            raise ValueError("jump_pos_m must be > 0 (or null)")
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
        if self.stale_fix_s is not None and not self.stale_fix_s > 0.0:
            raise ValueError("stale_fix_s must be > 0 (or null)")
        if not self.fast_fix_interval_s > 0.0:
            raise ValueError("fast_fix_interval_s must be > 0")
        if not self.anti_windup_rad_s > 0.0:
            raise ValueError("anti_windup_rad_s must be > 0")
        if self.lift_off_m is not None and not self.lift_off_m > 0.0:
            raise ValueError("lift_off_m must be > 0 (or null)")
        if self.derivatives is Derivatives.ESTIMATED and self.position_feedback is not PositionFeedback.FILTERED:
            raise ValueError("derivatives: estimated needs position_feedback: filtered (e and ė from the same estimate)")


def inner_capped(cfg: GpiConfig, tau_s: float) -> GpiConfig:
    """``cfg`` with each axis's poles faster than ω capped by the rotor lag τ (AxisPoles):
    ``inner_rad_s`` at ``inner_lag_product``/τ, the real pole ``real_scale``·ω at
    ``real_lag_product``/τ, never below ω (a product 0: no cap)."""
    def cap(a: AxisPoles) -> AxisPoles:
        if a.omega_rad_s is None or tau_s <= 0.0:
            return a
        w = float(a.omega_rad_s)
        if a.inner_rad_s is not None and a.inner_lag_product > 0.0:
            a = replace(a, inner_rad_s=max(w, min(a.inner_rad_s, a.inner_lag_product / tau_s)))
        if a.real_scale > 1.0 and a.real_lag_product > 0.0:
            a = replace(a, real_scale=max(1.0, min(a.real_scale, a.real_lag_product / (tau_s * w))))
        return a
    return replace(cfg, x=cap(cfg.x), y=cap(cfg.y), z=cap(cfg.z))


def drag_ned_feedforward(model: VehicleModel) -> tuple[float, float, float]:
    """The model's body linear drag as ``drag_ned_n_s_m`` (per NED axis): near level flight,
    the horizontal coefficient averaged over forward and right so it does not depend on yaw."""
    fx, fy, fz = model.linear_drag_frd_n_s_m
    return (0.5 * (fx + fy), 0.5 * (fx + fy), fz)
