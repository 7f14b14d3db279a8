# GPI (issue 3) on a helix: radius 2 m, climbing 0.3 m/s, 0.5 rad/s, yaw following the
# heading; the realistic Iris profile with motion-capture position fixes (100 Hz, 10 ms
# latency), no wind, and no sensor noise. Target: RMS position error after 5 s ≤ 1 cm.
#
# "No noise" is written as overrides rather than `sensor_noise: false` because the
# estimator refuses position fixes whose stated standard deviation is 0; the mocap fix keeps
# a 1 µm standard deviation, every other noise, bias walk and drift is 0.
name: gpi-helix
vehicle: iris
vehicle_overrides:
  sensors:
    position_source: mocap
    imu: {gyro_noise_density_rad_s_rthz: 0.0, gyro_bias_random_walk_rad_s2_rthz: 0.0,
          accel_noise_density_m_s2_rthz: 0.0, accel_bias_random_walk_m_s3_rthz: 0.0}
    mocap: {pos_noise_std_m: 1.0e-6}
    gps: {pos_noise_std_m: 1.0e-6, pos_noise_std_vertical_m: 1.0e-6, vel_noise_std_m_s: 1.0e-6}
    baro: {alt_noise_std_m: 1.0e-6}
    mag: {heading_noise_std_rad: 1.0e-6, field_noise_std_gauss: 1.0e-6}
controller: gpi
controller_profile: {}
start: {pos_ned_m: [2.0, 0.0, -2.0], yaw_deg: 90.0}
reference:
  kind: helix
  center_ned_m: [0.0, 0.0, -2.0]
  radius_m: 2.0
  climb_m_s: 0.3
  omega_rad_s: 0.5
  ramp_s: 3.0          # phase rate and climb rise smoothly from rest (C⁴) over 3 s
  yaw: heading
duration_s: 30.0
seed: 1
metrics_after_s: 5.0
