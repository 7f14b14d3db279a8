# The quadrotor of the TFL paper's simulations:
#   A. Akhtar, S. L. Waslander, C. Nielsen, "Path following for a quadrotor using dynamic
#   extension and transverse feedback linearization", IEEE CDC 2012, section VI:
#   m = 1 kg, Ix = Iy = Iz = 1 kg m^2, L = 0.3 m, g = 9.8 m/s^2.
# Rotor geometry is the paper's "+" configuration with its thrust mixer, eq. (3):
#   T1 front, T2 right, T3 back, T4 left; u_c = sum T, u_phi = T4 - T2, u_theta = T1 - T3,
#   u_psi = T1 - T2 + T3 - T4, acting as torque directly (C_z = 1/I_z carries no arm length),
#   hence torque_per_thrust_m = 1.
# Not in the paper (it models ideal, instantaneous, unbounded thrusts and no sensors or drag):
# the rotor limits (4 x 10 N, thrust-to-weight 4.1, enough for its slow spline following
# with the large 1 kg m^2 inertia), a 20 ms motor lag, the tilt limit and the sensor suite
# (motion capture, as a lab set-up of that era would fly it).
vehicle:
  name: tfl-paper
  source: "Akhtar, Waslander, Nielsen, CDC 2012, sec. VI (mass, inertia, arm, gravity) and eq. (3) (mixer)"
  mass_kg: 1.0
  inertia_kg_m2:
    - [1.0, 0.0, 0.0]
    - [0.0, 1.0, 0.0]
    - [0.0, 0.0, 1.0]
  gravity_m_s2: 9.8
  layout:
    kind: plus
    arm_length_m: 0.3
    first_spin: ccw
    max_thrust_n: 10.0
    min_thrust_n: 0.0
    time_constant_s: 0.02
    torque_per_thrust_m: 1.0
  max_tilt_deg: 35.0
  drag:
    linear_frd_n_s_m: [0.0, 0.0, 0.0]
    quadratic_frd_n_s2_m2: [0.0, 0.0, 0.0]
  ground:
    hard_impact_speed_m_s: 2.0
  sensors:
    position_source: mocap
    imu:
      rate_hz: 1000.0
      output_rate_hz: 250.0  # delta angle / velocity over 4 ms, as PX4's IMU_INTEG_RATE
      latency_s: 0.0
      gyro_noise_density_rad_s_rthz: 0.00018665
      gyro_bias_random_walk_rad_s2_rthz: 3.8785e-05
      accel_noise_density_m_s2_rthz: 0.00186
      accel_bias_random_walk_m_s3_rthz: 0.006
    mocap:
      kind: mocap
      rate_hz: 100.0
      latency_s: 0.01
      pos_noise_std_m: 0.001
      has_velocity: false
      dropout_probability: 0.0
    gps:
      kind: gps
      rate_hz: 10.0
      latency_s: 0.1
      pos_noise_std_m: 0.5
      pos_noise_std_vertical_m: 0.8
      vel_noise_std_m_s: 0.1
    baro:
      rate_hz: 50.0
      alt_noise_std_m: 0.1
    mag:
      rate_hz: 100.0
      heading_noise_std_rad: 0.01
      field_noise_std_gauss: 0.004
  seed: 1
