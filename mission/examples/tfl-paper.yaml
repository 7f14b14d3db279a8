# The TFL paper's section VI (Akhtar, Waslander, Nielsen, CDC 2012): the paper's vehicle
# (m = 1 kg, I = 1 kg m^2, L = 0.3 m), the controller's model 10 % off in inertia and arm
# length and 1 % off in mass, a quartic graph path 3 m up (NED z = -3), speed 1 m/s for
# t < 20 s, 0 for 20-40 s, -1 m/s after, yaw psi = sin(s), starting off the path.
# The paper does not give the quartic's coefficients; these, y = 1e-4 x (x-10)(x-20)(x-30),
# wiggle about y = 0 over the flown x range like its Fig. 2 (with inflection points).
name: tfl-paper
vehicle: tfl-paper
# Noise-free, as the paper's simulation. (Written as explicit zero noise rather than
# `sensor_noise: false`, which zeroes the motion-capture fix's claimed 1-sigma too and the
# estimator then refuses every fix; a 1e-6 m claimed 1-sigma keeps the fixes usable.)
sensor_noise: true
vehicle_overrides:
  sensors:
    imu: {gyro_noise_density_rad_s_rthz: 0.0, gyro_bias_random_walk_rad_s2_rthz: 0.0,
          accel_noise_density_m_s2_rthz: 0.0, accel_bias_random_walk_m_s3_rthz: 0.0}
    mocap: {pos_noise_std_m: 1.0e-6}
    baro: {alt_noise_std_m: 1.0e-6}
    mag: {heading_noise_std_rad: 1.0e-6, field_noise_std_gauss: 0.0}
controller: tfl
controller_profile: {motion_filter_rad_s: 2.0}
model_error: {mass_scale: 1.01, inertia_scale: 1.1, arm_scale: 1.1}
start: {pos_ned_m: [0.0, 1.0, -2.0], yaw_deg: 0.0}
reference:
  kind: path
  path: {kind: poly_graph, coeffs: [0.0, -0.6, 0.11, -0.006, 0.0001], z_m: -3.0, x_range_m: [-20.0, 50.0]}
  motion: {mode: speed, speed_m_s: [1.0, 0.0, -1.0], breaks_s: [20.0, 40.0]}
  yaw: {mode: sine, amplitude_rad: 1.0, wavenumber_rad_m: 1.0}
duration_s: 60.0
seed: 1
metrics_after_s: 15.0
