# Take-off from the ground into the gpi-helix helix with the GPI: the controller is engaged
# with idle rotors (N is singular at u = 0), spools the thrust up to m·g on the ground along
# a smoothstep, then engages the GPI bumplessly (u = m·g, u̇ = 0) and flies the climb and the
# helix. Iris with mocap and its sensor noise, no wind. Targets: no thrust step larger than
# 10 % of the weight between control ticks; helix RMS from 5 s into the helix ≤ 1 cm-ish.
name: gpi-takeoff-helix
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap}
sensor_noise: true
controller: gpi
controller_profile: {}
start: {pos_ned_m: [2.0, 0.0, 0.0], yaw_deg: 90.0}
reference:
  kind: sequence
  segments:
    # on the ground for 2 s (the GPI spools the rotors up to m·g in its first second), then a
    # C⁴ rest-to-rest climb of 2 m in 4 s, then the helix, ramped in from rest over 3 s
    - {kind: waypoints, points_ned_m: [[2.0, 0.0, 0.0], [2.0, 0.0, -2.0]], segment_s: [4.0],
       yaw_rad: 1.5707963267948966, delay_s: 2.0}
    - {kind: helix, center_ned_m: [0.0, 0.0, -2.0], radius_m: 2.0, climb_m_s: 0.3,
       omega_rad_s: 0.5, ramp_s: 3.0, yaw: heading}
duration_s: 30.0
seed: 1
metrics_after_s: 11.0
