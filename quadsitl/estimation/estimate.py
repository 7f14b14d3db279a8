"""The state estimate the flight stack publishes to control, guidance and telemetry."""

from __future__ import annotations

from dataclasses import dataclass

from firmware_sim.rotations import Quat, Vec3


@dataclass(frozen=True, slots=True, kw_only=True)
class StateEstimate:
    # (``Estimator.estimate`` builds it positionally, in this field order, at 250 Hz)
    t_us: int
    pos_ned_m: Vec3  # filtered position, relative to home
    vel_ned_m_s: Vec3
    q_ned_frd: Quat
    rate_frd_rad_s: Vec3  # gyro minus estimated bias
    yaw_rad: float
    # The latest raw measurements, for controllers that feed back outputs as the sensors
    # deliver them (GPI needs no derivative observer: it uses these, not the filter).
    pos_meas_ned_m: Vec3
    pos_meas_t_us: int
    heading_meas_rad: float
    attitude_valid: bool
    position_valid: bool
