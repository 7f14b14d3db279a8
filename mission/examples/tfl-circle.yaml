# TFL on a closed path: a 5 m-radius horizontal circle 2 m up, flown clockwise at a constant
# 2 m/s for several laps (lambda is unwrapped), nose along the tangent. The iris airframe with
# motion-capture positioning (a lab set-up), sensor noise on, no wind. It takes off from the
# ground 0.5 m outside the circle, 2 m below it.
name: tfl-circle
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap}
sensor_noise: true
controller: tfl
start: {pos_ned_m: [5.5, 0.0, 0.0], yaw_deg: 90.0}
reference:
  kind: path
  path: {kind: circle, center_ned_m: [0.0, 0.0, -2.0], radius_m: 5.0, clockwise: true}
  motion: {mode: speed, speed_m_s: [2.0]}
  yaw: {mode: tangent}
duration_s: 40.0
seed: 2
metrics_after_s: 12.0
