# The standard flight envelope of /work/shared/ENVELOPE.md as a campaign: GPI against the PID
# baseline on trajectories, TFL against the PID on paths, each with motion capture and with
# GPS. Every sample is flown by both controllers of its part with the same seed, so the same
# wind, gusts, turbulence, faults and sensor noise. 4 parts x 100 samples x 2 controllers =
# 800 flights of 25-30 s (about 22,000 simulated vehicle-seconds).
#   quadsitl campaign mission/examples/campaigns/envelope.yaml            # all cores
#   quadsitl campaign mission/examples/campaigns/envelope.yaml --ray auto # a running Ray cluster
# Not covered (the scenario format has no field for them yet): separate inertia errors per
# axis (one inertia_scale for all three) and a yaw profile of its own on circles and figure
# eights (waypoints have one). Every controller flies its defaults, as the daemon does.
name: envelope
sampler_seed: 1
n_samples: 100
base:
  vehicle: iris
  sensor_noise: true
  controller: pid
  reference: {kind: hover, pos_ned_m: [0.0, 0.0, -2.0]}   # replaced by the generators below
  wind:
    gusts: [{start_s: 10.0, duration_s: 2.0, peak_ned_m_s: [0.0, 0.0, 0.0]}]
    dryden: {intensity_m_s: 0.0, length_scale_m: 100.0}
  faults:
    - {kind: rotor_thrust_loss, rotor_index: 0, fraction: 0.0, start_s: 10.0}
    - {kind: sensor_dropout, sensor: position, start_s: 10.0, end_s: 10.5}
  duration_s: 25.0
dimensions:
  # the vehicle and the controller's model of it
  model_error.mass_scale: {uniform: [0.95, 1.05]}
  model_error.inertia_scale: {uniform: [0.85, 1.15]}
  model_error.arm_scale: {uniform: [0.95, 1.05]}
  vehicle_overrides.rotors.time_constant_s: {uniform: [0.015, 0.05]}
  vehicle_overrides.rotors.time_constant_down_s: {uniform: [0.015, 0.06]}
  faults[0].fraction: {uniform: [0.0, 0.15]}
  faults[0].rotor_index: [0, 1, 2, 3]
  faults[0].start_s: {uniform: [2.0, 20.0]}
  faults[1]: {generate: dropout, sensor: position, start_s: [2.0, 20.0], duration_s: [0.0, 1.0]}
  # air
  wind.steady_ned_m_s: {generate: vector, horizontal: [0.0, 6.0], vertical: [-0.5, 0.5]}
  wind.gusts[0].peak_ned_m_s: {generate: vector, horizontal: [0.0, 3.0], vertical: [-1.0, 1.0]}
  wind.gusts[0].duration_s: {uniform: [1.0, 4.0]}
  wind.gusts[0].start_s: {uniform: [0.0, 22.0]}
  wind.dryden.intensity_m_s: {uniform: [0.0, 1.0]}
  # inertial and air-data sensors: the profile's noise and bias walk x0.5 ... x2
  vehicle_overrides.sensors.imu.gyro_noise_density_rad_s_rthz: {times: {log_uniform: [0.5, 2.0]}}
  vehicle_overrides.sensors.imu.gyro_bias_random_walk_rad_s2_rthz: {times: {log_uniform: [0.5, 2.0]}}
  vehicle_overrides.sensors.imu.accel_noise_density_m_s2_rthz: {times: {log_uniform: [0.5, 2.0]}}
  vehicle_overrides.sensors.imu.accel_bias_random_walk_m_s3_rthz: {times: {log_uniform: [0.5, 2.0]}}
  vehicle_overrides.sensors.baro.alt_noise_std_m: {times: {log_uniform: [0.5, 2.0]}}
  vehicle_overrides.sensors.mag.heading_noise_std_rad: {times: {log_uniform: [0.5, 2.0]}}
  vehicle_overrides.sensors.mag.field_noise_std_gauss: {times: {log_uniform: [0.5, 2.0]}}
parts:
  - name: trajectories-mocap
    controllers: [pid, gpi]
    dimensions: &mocap
      vehicle_overrides.sensors.position_source: mocap
      vehicle_overrides.sensors.mocap.rate_hz: 100.0
      vehicle_overrides.sensors.mocap.pos_noise_std_m: {uniform: [0.001, 0.005]}
      vehicle_overrides.sensors.mocap.latency_s: {uniform: [0.005, 0.02]}
      reference: &trajectory {generate: trajectory, speed_m_s: [0.5, 4.0], tilt_deg: [3.0, 30.0]}
  - name: trajectories-gps
    controllers: [pid, gpi]
    controller_profiles: {gpi: {preset: gps}}   # what the daemon flies GPI with on GPS
    dimensions: &gps
      vehicle_overrides.sensors.position_source: gps
      vehicle_overrides.sensors.gps.pos_noise_std_m: {times: {log_uniform: [0.5, 2.0]}}
      vehicle_overrides.sensors.gps.pos_noise_std_vertical_m: {times: {log_uniform: [0.5, 2.0]}}
      vehicle_overrides.sensors.gps.vel_noise_std_m_s: {times: {log_uniform: [0.5, 2.0]}}
      reference: *trajectory
  - name: paths-mocap
    controllers: [pid, tfl]
    dimensions:
      <<: *mocap
      duration_s: 30.0
      reference: &path {generate: path, speed_m_s: [0.3, 2.0], duration_s: 30.0}
  - name: paths-gps
    controllers: [pid, tfl]
    controller_profiles: {tfl: {preset: gps}}   # what the daemon flies TFL with on GPS
    dimensions:
      <<: *gps
      duration_s: 30.0
      reference: *path
map: [wind.steady_ned_m_s.horizontal_m_s, reference.speed_m_s]
