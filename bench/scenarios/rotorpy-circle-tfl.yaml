# RotorPy 3.0's standard circle (2 m radius, 2.5 m/s, 20 s) as a TFL path flight, for the
# side-by-side speed bench (issue 14: TFL on the circle >= 25x RotorPy). The circle 2 m up,
# flown clockwise from its north point at 2.5 m/s (the motion prefilter brings the speed up
# from hover), nose along the tangent; the iris on motion capture, no sensor noise, no wind:
# like RotorPy's ideal run. Fly it with `quadsitl fly bench/scenarios/rotorpy-circle-tfl.yaml`.
name: rotorpy-circle-tfl
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap}
sensor_noise: false
controller: tfl
start: {pos_ned_m: [2.0, 0.0, -2.0], yaw_deg: 90.0}
reference:
  kind: path
  path: {kind: circle, center_ned_m: [0.0, 0.0, -2.0], radius_m: 2.0, clockwise: true}
  motion: {mode: speed, speed_m_s: [2.5]}
  yaw: {mode: tangent}
duration_s: 20.0
seed: 1
metrics_after_s: 5.0
