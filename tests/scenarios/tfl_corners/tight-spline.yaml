# TFL envelope corner: a closed waypoint spline whose tightest bend has a 1.0 m radius of
# curvature (the envelope's limit), flown at 1.5 m/s (2.25 m/s^2 centripetal there) for two
# laps, nose along the tangent. Iris on motion capture, sensor noise on, no wind: the path's
# curvature and torsion and the iris's drag are all the controller has to carry.
name: tfl-tight-spline
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap}
sensor_noise: true
controller: tfl
start: {pos_ned_m: [0.0, 0.0, -3.0], yaw_deg: 0.0}
reference:
  kind: path
  path:
    kind: spline
    closed: true
    waypoints_ned_m: [[0.0, 0.0, -3.0], [3.6, 0.0, -3.0], [5.52, 1.92, -3.0], [3.84, 3.84, -3.0],
                      [0.0, 4.08, -3.5], [-2.16, 1.92, -3.2]]
  motion: {mode: speed, speed_m_s: [1.5]}
  yaw: {mode: tangent}
duration_s: 32.0
seed: 11
metrics_after_s: 6.0
