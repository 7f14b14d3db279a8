# Clean paths: the path generator's families (open and closed splines, circles, ellipses,
# climbing helices, with stops and reversals in the speed profile, tangent / fixed / sine yaw)
# flown on motion capture with no wind, no sensor noise, no faults and the controller's model
# equal to the vehicle: what is left is the controller's own error. TFL against the PID's
# path follower, each sample flown by both with the same seed. The bar of issue 11: TFL's
# transverse RMS median < 1 cm here.
#   quadsitl campaign mission/examples/campaigns/paths_clean.yaml --out campaigns/paths_clean
name: paths_clean
sampler_seed: 11
n_samples: 30
base:
  vehicle: iris
  vehicle_overrides:
    sensors: {position_source: mocap}
  sensor_noise: false
  controller: pid
  reference: {kind: hover, pos_ned_m: [0.0, 0.0, -2.0]}   # replaced by the generator below
  duration_s: 30.0
parts:
  - name: paths-clean
    controllers: [pid, tfl]
    dimensions:
      reference: {generate: path, speed_m_s: [0.3, 2.0], duration_s: 30.0}
map: [reference.speed_m_s, reference.altitude_m]
