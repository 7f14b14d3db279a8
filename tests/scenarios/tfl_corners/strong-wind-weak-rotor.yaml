# TFL envelope corner, from the envelope campaign's row 451 (paths-mocap sample 25), which
# rolled over 1.2 s in: an open spline at 5 m altitude flown at 0.4 m/s, in a 5.4 m/s steady
# wind (the vehicle starts trimmed into it, 15 deg of tilt) with Dryden turbulence, the nose
# 115 deg off the commanded yaw; rotor 2 (front left) loses 15 % of its thrust at 6 s. Iris on
# motion capture with the campaign's sensor noise, rotor lag 49/45 ms, the model 1.8 % off in
# mass and 5 % in inertia.
name: tfl-strong-wind-weak-rotor
vehicle: iris
vehicle_overrides:
  sensors: {position_source: mocap, mocap: {rate_hz: 100.0, pos_noise_std_m: 0.0024, latency_s: 0.009}}
  rotors: {time_constant_s: 0.049, time_constant_down_s: 0.045}
sensor_noise: true
controller: tfl
model_error: {mass_scale: 1.018, inertia_scale: 1.053, arm_scale: 0.998}
start: {pos_ned_m: [7.152, -0.563, -5.426], yaw_deg: 12.7}
reference:
  kind: path
  path:
    kind: spline
    closed: false
    waypoints_ned_m: [[6.993, -0.730, -5.426], [9.988, 0.157, -4.983], [8.483, 4.783, -5.128],
                      [-0.055, 7.976, -4.999], [-11.438, 6.147, -4.574], [-8.940, -1.102, -4.850],
                      [-8.255, -3.752, -5.345]]
  motion: {mode: speed, speed_m_s: [0.412]}
  yaw: {mode: sine, yaw_rad: 2.247, amplitude_rad: 0.456, wavenumber_rad_m: 0.393, phase_rad: 6.139}
wind:
  steady_ned_m_s: [4.176, -3.408, 0.163]
  dryden: {intensity_m_s: 0.468, length_scale_m: 100.0}
faults: [{kind: rotor_thrust_loss, rotor_index: 2, fraction: 0.15, start_s: 6.0}]
duration_s: 14.0
seed: 61171061
metrics_after_s: 0.0
