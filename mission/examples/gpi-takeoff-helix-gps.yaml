# gpi-takeoff-helix with GPS instead of motion capture (10 Hz, 0.5 m / 0.8 m noise, 100 ms
# latency) and the GPS controller profile (gpi-profile-gps.yaml: filtered position, 3 rad/s).
# The paper's raw-fix GPI does not fly on GPS; this is what the GPI structure gives there.
#
# Take-off from the ground into the gpi-helix helix with the GPI: the controller is engaged
# with idle rotors (N is singular at u = 0), spools the thrust up to m·g on the ground along
# a smoothstep, then engages the GPI bumplessly (u = m·g, u̇ = 0) and flies the climb and the
# helix. Iris with GPS and its sensor noise, no wind. Targets: no thrust step larger than
# 10 % of the weight between control ticks; helix RMS from 5 s into the helix ≤ 0.3 m.
name: gpi-takeoff-helix-gps
vehicle: iris
vehicle_overrides:
  sensors: {position_source: gps}
sensor_noise: true
controller: gpi
controller_profile: gpi-profile-gps.yaml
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
