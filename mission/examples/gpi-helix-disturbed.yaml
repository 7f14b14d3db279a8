# gpi-helix with everything the GPI paper claims to reject, and a few things it does not
# model: the controller's model 10 % off in inertia and 1 % in mass, 20 ms motor lag (up and
# down), a 1 − cos gust of 3 m/s peak (north-east, at t = 15 s for 3 s), Dryden turbulence
# (0.5 m/s) and the Iris profile's sensor noise (mocap 1 mm, IMU, magnetometer 0.01 rad).
# Target: no crash, RMS ≤ 10 cm from 5 s into the helix on.
#
# It starts on the ground and takes off into the helix: a start in the air with idle
# rotors leaves the estimator's accelerometer alignment in free fall (garbage attitude with
# noise on), which no controller survives. Metrics from t = 11 s = helix start (6 s) + 5 s.
# Fly the baseline on the same seed with `--controller pid` (bench/bench_gpi.py does).
name: gpi-helix-disturbed
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap}
  rotors: {time_constant_s: 0.02, time_constant_down_s: 0.02}
sensor_noise: true
controller: gpi
controller_profile: {}
model_error: {mass_scale: 1.01, inertia_scale: 1.1}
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
wind:
  gusts: [{start_s: 15.0, duration_s: 3.0, peak_ned_m_s: [2.1213, 2.1213, 0.0]}]
  dryden: {intensity_m_s: 0.5, length_scale_m: 100.0, airspeed_m_s: 5.0}
duration_s: 40.0
seed: 1
metrics_after_s: 11.0
