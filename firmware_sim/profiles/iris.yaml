# 3DR Iris quadrotor as PX4's Gazebo SITL models it:
#   PX4/PX4-SITL_gazebo-classic, models/iris/iris.sdf.jinja
#   base_link mass 1.5 kg, ixx = iyy = 0.029125, izz = 0.055225 kg m^2;
#   rotor joints (Gazebo FLU) rotor_0 (0.13, -0.22, 0.023) ccw, rotor_1 (-0.13, 0.20, 0.023) ccw,
#   rotor_2 (0.13, 0.22, 0.023) cw, rotor_3 (-0.13, -0.20, 0.023) cw  -> FRD: y and z negated;
#   gazebo_motor_model: motorConstant 5.84e-06 N/(rad/s)^2, maxRotVelocity 1100 rad/s
#   (max thrust 5.84e-6 * 1100^2 = 7.066 N), momentConstant 0.06 m, timeConstantUp 0.0125 s,
#   timeConstantDown 0.025 s, rotorDragCoefficient 0.000175;
#   IMU plugin noise (gyro 0.00018665 rad/s/sqrt(Hz), random walk 3.8785e-05; accel 0.00186
#   m/s^2/sqrt(Hz), random walk 0.006), barometer 50 Hz, magnetometer 100 Hz with noise
#   density 0.0004 gauss/sqrt(Hz) (-> 0.004 gauss per sample).
# Rotor order is PX4's quad-X motor order (1 front-right, 2 back-left, 3 front-left, 4 back-right).
# Derived / estimated here (not in the SDF):
#   linear drag, horizontal: rotor drag 4 x 0.000175 x omega_hover (793 rad/s) = 0.555 N s/m;
#   quadratic drag 0.5 rho Cd A with Cd = 1: side area 0.47 x 0.11 m -> 0.032, top 0.47 x 0.47 m
#   -> 0.135 N s^2/m^2; GPS noise and latency typical of a u-blox M8 class receiver;
#   max tilt 35 deg, a conservative choice (PX4's MPC_TILTMAX_AIR default is 45 deg).
vehicle:
  name: iris
  source: "PX4/PX4-SITL_gazebo-classic models/iris/iris.sdf.jinja (mass, inertia, rotor positions, motor constants, IMU/mag/baro rates and noise)"
  mass_kg: 1.5
  inertia_kg_m2:
    - [0.029125, 0.0, 0.0]
    - [0.0, 0.029125, 0.0]
    - [0.0, 0.0, 0.055225]
  gravity_m_s2: 9.80665
  rotors:
    - {pos_frd_m: [0.13, 0.22, -0.023], spin: ccw, max_thrust_n: 7.0664, min_thrust_n: 0.0,
       time_constant_s: 0.0125, time_constant_down_s: 0.025, torque_per_thrust_m: 0.06,
       thrust_coeff_n_s2_rad2: 5.84e-06}
    - {pos_frd_m: [-0.13, -0.20, -0.023], spin: ccw, max_thrust_n: 7.0664, min_thrust_n: 0.0,
       time_constant_s: 0.0125, time_constant_down_s: 0.025, torque_per_thrust_m: 0.06,
       thrust_coeff_n_s2_rad2: 5.84e-06}
    - {pos_frd_m: [0.13, -0.22, -0.023], spin: cw, max_thrust_n: 7.0664, min_thrust_n: 0.0,
       time_constant_s: 0.0125, time_constant_down_s: 0.025, torque_per_thrust_m: 0.06,
       thrust_coeff_n_s2_rad2: 5.84e-06}
    - {pos_frd_m: [-0.13, 0.20, -0.023], spin: cw, max_thrust_n: 7.0664, min_thrust_n: 0.0,
       time_constant_s: 0.0125, time_constant_down_s: 0.025, torque_per_thrust_m: 0.06,
       thrust_coeff_n_s2_rad2: 5.84e-06}
  max_tilt_deg: 35.0
  drag:
    linear_frd_n_s_m: [0.555, 0.555, 0.1]
    quadratic_frd_n_s2_m2: [0.032, 0.032, 0.135]
    angular_frd_n_m_s_rad: [0.0, 0.0, 0.0]
  ground:
    hard_impact_speed_m_s: 2.0
  sensors:
    position_source: gps
    imu:
      rate_hz: 1000.0
      output_rate_hz: 250.0  # delta angle / velocity over 4 ms, as PX4's IMU_INTEG_RATE
      latency_s: 0.0
      gyro_noise_density_rad_s_rthz: 0.00018665
      gyro_bias_random_walk_rad_s2_rthz: 3.8785e-05
      accel_noise_density_m_s2_rthz: 0.00186
      accel_bias_random_walk_m_s3_rthz: 0.006
    gps:
      kind: gps
      rate_hz: 10.0
      latency_s: 0.1
      pos_noise_std_m: 0.5
      pos_noise_std_vertical_m: 0.8
      vel_noise_std_m_s: 0.1
      has_velocity: true
      dropout_probability: 0.0
    mocap:
      kind: mocap
      rate_hz: 100.0
      latency_s: 0.01
      pos_noise_std_m: 0.001
      has_velocity: false
    baro:
      rate_hz: 50.0
      latency_s: 0.0
      alt_noise_std_m: 0.1
      drift_random_walk_m_rts: 0.0
    mag:
      rate_hz: 100.0
      latency_s: 0.0
      heading_noise_std_rad: 0.01
      field_noise_std_gauss: 0.004
  seed: 1
