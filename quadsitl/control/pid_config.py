"""Configuration of the baseline cascaded PID (``quadsitl.control.pid``): gains and limits.

Units: position and velocity gains in 1/s and 1/s² (accelerations per error), rate-loop gains
in angular acceleration per rate error (1/s, 1/s²), derivative gains dimensionless; limits
in SI units (tilt in degrees, as scenario files write it). Loaded from a scenario's
``controller_profile:`` with ``qsconfig.from_mapping``; range errors are
``ValueError`` reported with the key path.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True, kw_only=True)
class PidConfig:
    """Gains and limits; defaults tuned on the Iris profile.

    Tuning (closed loop on the Iris profile, GPS and mocap, and on a test plant with the
    inertia 0.7–1.5× the model's, motor lag 12.5–40 ms and 2 ms extra delay): the rate loop
    as fast as the motor lag allows with damping (P 25/s, D 0.25); attitude about 1/3 of it
    (8/s); velocity 6/s and position 2.5/s, the highest pair that stays free of limit cycles
    at 1.5× inertia — tracking error on a helix is mostly the unmodelled rotor drag, which
    falls as 1/(K_v K_p). Large steps are shaped by the square-root braking curve instead of
    a lower gain. z: thrust acts without the attitude lag, so 8/s and 2/s.
    """

    # 1. position P [1/s]
    pos_p_xy: float = 2.5
    pos_p_z: float = 2.0
    vel_max_xy_m_s: float = 5.0
    vel_max_up_m_s: float = 3.0
    vel_max_down_m_s: float = 1.5
    # Far from the reference the position P becomes ArduPilot's square-root controller, so
    # the velocity it asks for can still be braked to rest at this deceleration (a linear P
    # with a high gain overshoots a large step once tilt saturates).
    brake_acc_xy_m_s2: float = 3.0
    brake_acc_z_m_s2: float = 2.5
    # 2. velocity PID: P [1/s], I [1/s²], D [-] (on the measured acceleration)
    vel_p_xy: float = 6.0
    vel_i_xy: float = 3.0
    vel_d_xy: float = 0.1
    vel_p_z: float = 8.0
    vel_i_z: float = 4.0
    vel_d_z: float = 0.0
    vel_i_max_xy_m_s2: float = 2.0  # integrator limits, as acceleration
    vel_i_max_z_m_s2: float = 3.0
    # The integrators see the velocity error clamped to this: a transient (a step, a gust)
    # charges them slowly, a steady disturbance is still integrated out fully.
    vel_i_err_max_m_s: float = 0.5
    # ... and integrate only within this distance of the reference (conditional integration:
    # a steady disturbance leaves a small position error, a large move is a transient).
    vel_i_band_m: float = 0.5
    acc_d_cutoff_hz: float = 10.0  # low-pass on the measured acceleration for the D term
    # 3. thrust vector
    tilt_max_deg: float | None = None  # None: the model's max_tilt_rad
    thrust_min_frac: float = 0.08  # of the model's maximum total thrust
    thrust_max_frac: float = 0.9  # leaves room for attitude torque at full collective
    # engage(): the thrust difference the integrator does not hold fades out over this time
    engage_blend_s: float = 0.3
    # Control authority: the gains above suit a vehicle that can reach this roll/pitch
    # angular acceleration at hover thrust (Iris: 63 rad/s² in pitch). A weaker vehicle (the
    # TFL paper's, 1 kg·m² and 0.3 m arms: 1.5 rad/s²) gets every loop's bandwidth scaled by
    # k = √(α/α_ref) ≤ 1 (P × k, I × k², D unchanged) — a saturating double integrator's
    # reachable bandwidth goes as √α. Never scaled up. Set auto_scale: false to fly the
    # gains as written.
    auto_scale: bool = True
    authority_ref_rad_s2: float = 50.0
    # 4. attitude P [1/s]
    att_p_roll: float = 8.0
    att_p_pitch: float = 8.0
    att_p_yaw: float = 3.0
    rate_max_rp_rad_s: float = 3.8  # 220 °/s as PX4
    rate_max_yaw_rad_s: float = 2.0
    # 5. rate PID: P [1/s], I [1/s²], D [-] (on the measured angular acceleration)
    rate_p_rp: float = 25.0
    rate_i_rp: float = 15.0
    rate_d_rp: float = 0.25
    rate_p_yaw: float = 8.0
    rate_i_yaw: float = 4.0
    rate_d_yaw: float = 0.0
    rate_i_max_rp_rad_s2: float = 10.0
    rate_i_max_yaw_rad_s2: float = 5.0
    rate_d_cutoff_hz: float = 40.0

    def __post_init__(self) -> None:
        positive = ("pos_p_xy", "pos_p_z", "vel_max_xy_m_s", "vel_max_up_m_s", "vel_max_down_m_s",
                    "vel_p_xy", "vel_p_z", "acc_d_cutoff_hz", "att_p_roll", "att_p_pitch",
                    "att_p_yaw", "rate_max_rp_rad_s", "rate_max_yaw_rad_s", "rate_p_rp",
                    "rate_p_yaw", "rate_d_cutoff_hz", "thrust_max_frac", "brake_acc_xy_m_s2",
                    "brake_acc_z_m_s2", "engage_blend_s", "authority_ref_rad_s2")
        for name in positive:
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name}: must be > 0")
        nonneg = ("vel_i_xy", "vel_d_xy", "vel_i_z", "vel_d_z", "vel_i_max_xy_m_s2",
                  "vel_i_max_z_m_s2", "vel_i_err_max_m_s", "vel_i_band_m", "thrust_min_frac", "rate_i_rp", "rate_d_rp", "rate_i_yaw",
                  "rate_d_yaw", "rate_i_max_rp_rad_s2", "rate_i_max_yaw_rad_s2")
        for name in nonneg:
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name}: must be >= 0")
        if not self.thrust_min_frac < self.thrust_max_frac <= 1.0:
            raise ValueError("thrust_max_frac: must be in (thrust_min_frac, 1]")
        if self.tilt_max_deg is not None and not 0.0 < self.tilt_max_deg < 90.0:
            raise ValueError("tilt_max_deg: must be in (0, 90)")
