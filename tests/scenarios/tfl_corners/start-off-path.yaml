# TFL envelope corner: hovering 2 m off a 4 m-radius circle (1.6 m outside it, 1.2 m below),
# engaging there and joining the circle while flying it at 2 m/s, yaw a sine profile along
# the path. Iris on motion capture, sensor noise on, a 2 m/s steady wind.
name: tfl-start-off-path
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap}
sensor_noise: true
controller: tfl
start: {pos_ned_m: [5.6, 0.0, -1.8], yaw_deg: 0.0}
reference:
  kind: path
  path: {kind: circle, center_ned_m: [0.0, 0.0, -3.0], radius_m: 4.0, clockwise: true}
  motion: {mode: speed, speed_m_s: [2.0]}
  yaw: {mode: sine, amplitude_rad: 0.8, wavenumber_rad_m: 0.3}
wind: {steady_ned_m_s: [0.0, 2.0, 0.0]}
duration_s: 30.0
seed: 5
# the first 0-10 s are the approach: the whole flight's max is checked separately
metrics_after_s: 10.0
