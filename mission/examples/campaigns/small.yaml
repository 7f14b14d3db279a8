# A small campaign for the README: 24 flights of 15 s, under a minute on 2 idle cores.
# GPI against the PID on 6 random trajectories, TFL against the PID on 6 random paths, each
# sample flown by both controllers with the same seed (the same noise, wind and gusts), in a
# random steady wind of up to 3 m/s, with the model up to 3 % off in mass and motor lag
# 15 ... 40 ms. The Iris airframe positioned by motion capture.
# Run: quadsitl campaign mission/examples/campaigns/small.yaml --out campaigns/small
name: small
sampler_seed: 7
n_samples: 6
base:
  vehicle: iris
  vehicle_overrides:
    sensors: {position_source: mocap}
  sensor_noise: true
  controller: pid
  reference: {kind: hover, pos_ned_m: [0.0, 0.0, -2.0]}   # replaced by the generators below
  duration_s: 15.0
dimensions:
  wind.steady_ned_m_s: {generate: vector, horizontal: [0.0, 3.0], vertical: [0.0, 0.0]}
  model_error.mass_scale: {uniform: [0.97, 1.03]}
  vehicle_overrides.rotors.time_constant_s: {log_uniform: [0.015, 0.04]}
parts:
  - name: trajectories
    controllers: [pid, gpi]
    dimensions:
      reference: {generate: trajectory, speed_m_s: [0.5, 3.0], tilt_deg: [3.0, 20.0]}
  - name: paths
    controllers: [pid, tfl]
    controller_profiles:
      tfl:   # the poles of mission/examples/tfl-spline.yaml, for the Iris
        transverse_poles: [-2.0, -2.5, -3.0, -3.5, -1.5]
        speed_poles: [-1.5, -2.0, -2.5, -1.0]
        transverse_clip_m: 1.0
    dimensions:
      reference: {generate: path, speed_m_s: [0.3, 1.5], duration_s: 15.0}
map: [wind.steady_ned_m_s.horizontal_m_s, reference.speed_m_s]
