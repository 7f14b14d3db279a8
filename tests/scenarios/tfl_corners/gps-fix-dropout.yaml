# TFL envelope corner, from the envelope campaign's row 607 (paths-gps sample 3), which
# rolled over as the fix came back: a 5.6 m helix climbing 1 m per turn flown at 1.5 m/s on
# GPS (0.26 m / 1.47 m noise), in a 2.7 m/s steady wind with Dryden turbulence; the position
# fix drops out for 0.96 s at 8.9 s (past the estimator's 1 s timeout with the receiver's
# latency) and rotor 3 (back right) loses 14 % of its thrust at 12 s. The transverse error is
# mostly the estimate's: it is compared with the PID's path follower on the same flight.
name: tfl-gps-fix-dropout
vehicle: iris
vehicle_overrides:
  sensors:
    position_source: gps
    gps: {pos_noise_std_m: 0.265, pos_noise_std_vertical_m: 1.472, vel_noise_std_m_s: 0.130}
  rotors: {time_constant_s: 0.039, time_constant_down_s: 0.055}
sensor_noise: true
controller: tfl
model_error: {mass_scale: 0.985, inertia_scale: 0.953, arm_scale: 1.005}
start: {pos_ned_m: [-5.138, -2.446, -5.688], yaw_deg: 136.5}
reference:
  kind: path
  path:
    kind: helix
    center_ned_m: [0.0, 0.0, -5.688]
    radius_m: 5.621
    climb_per_turn_m: 0.977
    clockwise: true
    start_angle_rad: 3.551
  motion: {mode: speed, speed_m_s: [1.488]}
  yaw: {mode: fixed, yaw_rad: 2.382}
wind:
  steady_ned_m_s: [-2.741, -0.058, -0.322]
  dryden: {intensity_m_s: 0.386, length_scale_m: 100.0}
faults:
  - {kind: sensor_dropout, sensor: position, start_s: 8.873, end_s: 9.834}
  - {kind: rotor_thrust_loss, rotor_index: 3, fraction: 0.14, start_s: 12.0}
duration_s: 18.0
seed: 713237256
metrics_after_s: 5.0
