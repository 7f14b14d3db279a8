# The same circle as rotorpy_circle.yaml as a path (what TFL follows): radius 2 m, 2 m up,
# counter-clockwise seen from above like RotorPy's, at 2.5 m/s, 20 s.
name: rotorpy-circle-path
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap}
sensor_noise: true
controller: tfl
start: {pos_ned_m: [2.0, 0.0, -2.0], yaw_deg: 90.0}
reference:
  kind: path
  path: {kind: circle, center_ned_m: [0.0, 0.0, -2.0], radius_m: 2.0, clockwise: false}
  motion: {mode: speed, speed_m_s: [2.5]}
  yaw: {mode: tangent}
duration_s: 20.0
seed: 1
metrics_after_s: 5.0
