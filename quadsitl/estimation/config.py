"""Configuration of the state estimator (``estimator.Estimator``): gains, noises, timing.

Units as the field names say (SI; rates in Hz, times in s). Built from a mapping with
``qsconfig.from_mapping``; out-of-range values raise ``ValueError`` naming the field.
"""

from __future__ import annotations

from dataclasses import dataclass


@dataclass(frozen=True, slots=True, kw_only=True)
class EstimatorConfig:
    gravity_m_s2: float = 9.81
    # --- attitude (Mahony): gains in rad/s per unit error; tilt settles in ~1/att_kp s
    att_kp: float = 0.5
    att_ki: float = 0.01  # gyro bias from the accelerometer (roll/pitch axes); small: its noise costs more than the Iris gyro bias
    mag_kp: float = 0.4
    mag_ki: float = 0.01  # gyro bias from the heading (yaw axis)
    align_s: float = 1.5  # after the first IMU sample the gains are boosted, to align fast
    align_gain: float = 10.0
    acc_gate_m_s2: float = 2.0  # accel correction fades to 0 as ||f| − g| reaches this
    gyro_bias_max_rad_s: float = 0.2
    acc_kin_tau_s: float = 0.1  # low-pass on the kinematic acceleration used as reference
    # --- position/velocity KF
    accel_noise_m_s2: float = 0.1  # σ_a, m/s²/√Hz: accelerometer noise + attitude error × g
    accel_bias_noise: float = 0.02  # σ_b, m/s³/√Hz: how fast the NED accel bias may move
    accel_bias_max_m_s2: float = 1.5
    init_pos_std_m: float = 0.1
    init_vel_std_m_s: float = 0.1
    init_bias_std_m_s2: float = 0.3
    use_baro: bool = True
    baro_std_m: float = 0.5
    innovation_gate_sigma: float = 5.0  # fixes beyond this many σ are rejected ...
    max_rejected_fixes: int = 5  # ... until this many in a row: then the filter resets to them
    # --- timing
    imu_dt_max_s: float = 0.02  # a longer IMU gap is integrated as this long
    # IMU samples are summed (delta angle, delta velocity) and the filter propagated over
    # their interval at least this often, and before every fusion or published estimate
    # (EKF2 downsamples its IMU likewise). 0: propagate on every sample.
    imu_batch_s: float = 0.004
    imu_timeout_s: float = 0.1
    position_timeout_s: float = 1.0
    history_s: float = 0.5  # latencies up to this are compensated; older samples are dropped
    max_extrapolation_s: float = 0.05

    def __post_init__(self) -> None:
        for name in ("gravity_m_s2", "accel_noise_m_s2", "accel_bias_noise", "init_pos_std_m",
                     "init_vel_std_m_s", "init_bias_std_m_s2", "baro_std_m", "imu_dt_max_s",
                     "imu_timeout_s", "position_timeout_s", "history_s", "innovation_gate_sigma",
                     "acc_gate_m_s2", "align_gain", "acc_kin_tau_s"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name}: must be > 0")
        for name in ("att_kp", "att_ki", "mag_kp", "mag_ki", "align_s", "max_extrapolation_s",
                     "gyro_bias_max_rad_s", "accel_bias_max_m_s2", "imu_batch_s"):
            if not getattr(self, name) >= 0.0:
                raise ValueError(f"{name}: must be >= 0")
        if self.max_rejected_fixes < 1:
            raise ValueError("max_rejected_fixes: must be >= 1")
