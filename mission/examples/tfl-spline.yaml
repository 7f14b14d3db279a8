# TFL along a smooth (degree-7, C6) spline through six waypoints, open: it takes off from the
# ground 1 m below the first waypoint onto the path, flies it at 1.5 m/s nose along the
# tangent, and stops on the path at t = 30 s (the path is 46 m long). The iris airframe
# (drag, rotor lag and limits, IMU/baro/mag noise, model 2 % off in mass, 5 % in inertia),
# positioned by motion capture (1 mm, 100 Hz, 10 ms latency), in a 2 m/s steady north-east
# wind with Dryden turbulence (0.5 m/s) and one 2 m/s gust. The controller's defaults: the
# drag in its model and its disturbance observer carry the wind drag that turns with the heading.
name: tfl-spline
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap}
sensor_noise: true
controller: tfl
model_error: {mass_scale: 1.02, inertia_scale: 1.05, arm_scale: 1.0}
start: {pos_ned_m: [-1.0, 0.0, 0.0], yaw_deg: 0.0}
reference:
  kind: path
  path:
    kind: spline
    closed: false
    waypoints_ned_m: [[0.0, 0.0, -1.0], [8.0, 2.0, -4.0], [14.0, 10.0, -5.0], [10.0, 18.0, -6.0],
                      [2.0, 20.0, -5.0], [-4.0, 14.0, -4.0]]
  motion: {mode: speed, speed_m_s: [1.5, 0.0], breaks_s: [30.0]}
  yaw: {mode: tangent}
wind:
  steady_ned_m_s: [1.4, 1.4, 0.0]
  dryden: {intensity_m_s: 0.5, length_scale_m: 50.0}
  gusts: [{start_s: 15.0, duration_s: 3.0, peak_ned_m_s: [0.0, 2.0, 0.0]}]
duration_s: 45.0
seed: 3
metrics_after_s: 10.0
