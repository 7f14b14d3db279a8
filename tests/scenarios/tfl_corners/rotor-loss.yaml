# TFL envelope corner: a tilted ellipse (6 m x 3 m, 15 deg) flown at 1.5 m/s in a 3 m/s
# steady wind; at 12 s rotor 0 (front right) loses 15 % of its thrust, for good. Iris on
# motion capture, sensor noise on, rotor lag 40/50 ms, the model 2 % off in mass.
name: tfl-rotor-loss
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap}
  rotors: {time_constant_s: 0.04, time_constant_down_s: 0.05}
sensor_noise: true
controller: tfl
model_error: {mass_scale: 1.02, inertia_scale: 1.0, arm_scale: 1.0}
start: {pos_ned_m: [6.0, 0.0, -3.0], yaw_deg: 90.0}
reference:
  kind: path
  path:
    kind: spline
    closed: true
    waypoints_ned_m: [[6.0, 0.0, -3.0], [5.196, 1.449, -2.612], [3.0, 2.51, -2.328], [0.0, 2.898, -2.224],
                      [-3.0, 2.51, -2.328], [-5.196, 1.449, -2.612], [-6.0, 0.0, -3.0], [-5.196, -1.449, -3.388],
                      [-3.0, -2.51, -3.672], [0.0, -2.898, -3.776], [3.0, -2.51, -3.672], [5.196, -1.449, -3.388]]
  motion: {mode: speed, speed_m_s: [1.5]}
  yaw: {mode: tangent}
wind: {steady_ned_m_s: [3.0, 0.0, 0.0]}
faults: [{kind: rotor_thrust_loss, rotor_index: 0, fraction: 0.15, start_s: 12.0}]
duration_s: 40.0
seed: 7
metrics_after_s: 8.0
