# TFL envelope corner: an open spline flown at 1.5 m/s, stopped (15-20 s), then flown back
# at 1.5 m/s, in a 2.2 m/s steady wind with Dryden turbulence (0.5 m/s) and a 2 m/s gust
# across the path at 12 s; sensor noise on, motion capture, the model 3 % off in mass and
# 10 % in inertia. Nose along the tangent (it turns round at the reversal).
name: tfl-reversal-wind
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap}
sensor_noise: true
controller: tfl
model_error: {mass_scale: 1.03, inertia_scale: 1.1, arm_scale: 1.0}
start: {pos_ned_m: [0.0, 0.0, -2.0], yaw_deg: 0.0}
reference:
  kind: path
  path:
    kind: spline
    closed: false
    waypoints_ned_m: [[0.0, 0.0, -2.0], [6.0, 2.0, -3.0], [10.0, 8.0, -3.5], [6.0, 13.0, -3.0],
                      [0.0, 12.0, -2.5], [-3.0, 7.0, -2.0]]
  motion: {mode: speed, speed_m_s: [1.5, 0.0, -1.5], breaks_s: [15.0, 20.0]}
  yaw: {mode: tangent}
wind:
  steady_ned_m_s: [2.0, 1.0, 0.0]
  dryden: {intensity_m_s: 0.5, length_scale_m: 50.0}
  gusts: [{start_s: 12.0, duration_s: 2.0, peak_ned_m_s: [0.0, 2.0, 0.0]}]
duration_s: 35.0
seed: 1
metrics_after_s: 8.0
