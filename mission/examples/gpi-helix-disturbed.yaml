# gpi-helix with everything the GPI paper claims to reject, and a few things it does not
# model: the controller's model 10 % off in inertia and 1 % in mass, 20 ms motor lag (up and
# down), a 1 − cos gust of 3 m/s peak, Dryden turbulence, and the Iris profile's sensor
# noise (mocap 1 mm, IMU, magnetometer 0.01 rad). Target: no crash, RMS ≤ 10 cm after 5 s.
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
start: {pos_ned_m: [2.0, 0.0, -2.0], yaw_deg: 90.0}
reference:
  kind: helix
  center_ned_m: [0.0, 0.0, -2.0]
  radius_m: 2.0
  climb_m_s: 0.3
  omega_rad_s: 0.5
  ramp_s: 3.0
  yaw: heading
wind:
  gusts: [{start_s: 10.0, duration_s: 3.0, peak_ned_m_s: [2.1213, 2.1213, 0.0]}]
  dryden: {intensity_m_s: 0.5, length_scale_m: 100.0, airspeed_m_s: 5.0}
duration_s: 30.0
seed: 1
metrics_after_s: 5.0
