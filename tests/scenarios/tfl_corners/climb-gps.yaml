# TFL envelope corner: a closed spline climbing and sinking 2 m over each 32 m lap, flown at
# 1.5 m/s on GPS (the iris profile's u-blox-class receiver: 0.5 m / 0.8 m noise, 10 Hz, 0.1 s
# latency) with a 3 m/s steady wind and Dryden turbulence (0.5 m/s). The transverse error is
# mostly the estimate's: it is compared with the PID's path follower on the same flight.
name: tfl-climb-gps
vehicle: iris
vehicle_overrides:
  sensors: {position_source: gps}
sensor_noise: true
controller: tfl
start: {pos_ned_m: [5.0, 0.0, -3.0], yaw_deg: 90.0}
reference:
  kind: path
  path:
    kind: spline
    closed: true
    waypoints_ned_m: [[5.0, 0.0, -3.0], [1.545, 4.755, -4.0], [-4.045, 2.939, -5.0], [-4.045, -2.939, -4.0],
                      [1.545, -4.755, -3.0]]
  motion: {mode: speed, speed_m_s: [1.5]}
  yaw: {mode: tangent}
wind:
  steady_ned_m_s: [-2.1, 2.1, 0.0]
  dryden: {intensity_m_s: 0.5, length_scale_m: 50.0}
duration_s: 45.0
seed: 4
metrics_after_s: 12.0
