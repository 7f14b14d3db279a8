# RotorPy's standard circle for bench/bench_rotorpy.py: radius 2 m at 2.5 m/s (1.25 rad/s),
# 20 s, flown from a point on the circle 2 m up. The iris with motion capture, sensor noise
# on, no wind; the flight stack in full (estimator 250 Hz, controller 500 Hz, physics 1 kHz).
# No ramp: RotorPy's reference starts at full speed too.
name: rotorpy-circle
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap}
sensor_noise: true
controller: pid
start: {pos_ned_m: [2.0, 0.0, -2.0], yaw_deg: 0.0}
reference:
  kind: circle
  center_ned_m: [0.0, 0.0, -2.0]
  radius_m: 2.0
  omega_rad_s: 1.25
  yaw: 0.0
duration_s: 20.0
seed: 1
metrics_after_s: 5.0
