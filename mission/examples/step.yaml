# From a hover 2 m up, a step of 5 m north at t = 5 s, with the baseline cascaded PID.
name: step
vehicle: iris
controller: pid
start: {pos_ned_m: [0.0, 0.0, -2.0], yaw_deg: 0.0}
reference:
  kind: step
  start_ned_m: [0.0, 0.0, -2.0]
  target_ned_m: [5.0, 0.0, -2.0]
  t_step_s: 5.0
duration_s: 20.0
seed: 1
metrics_after_s: 15.0
