# TFL envelope corner, from the envelope campaign's row 1833 (paths-gps sample 166;
# `quadsitl campaign replay DIR 1833 --scenario-out F`): a 1.05 m/s open spline on GPS in
# 4.6 m/s steady wind; the position fix drops out for 0.65 s at 3.4 s. Flown with the `gps`
# preset, as the daemon flies TFL on GPS: the disturbance observer held through the dropout
# (`observer_fix_hold_s`). With the observer at 15/s and no hold, the dead-reckoned velocity's
# drift and the returning fix's correction read as pushes: 0.162 m RMS, 0.79 m max.
name: tfl-gps-dropout-in-wind
vehicle: iris
sensor_noise: true
controller: tfl
reference:
  kind: path
  path:
    kind: spline
    closed: false
    waypoints_ned_m:
    - - 2.7393978362548745
      - 7.06983866765498
      - -2.5058699192501046
    - - -1.3934713668674141
      - 7.24098429931418
      - -2.54989667911316
    - - -4.7283555875283865
      - -1.348262266771975
      - -2.1729864255276565
    - - -3.7825464328603897
      - -4.215054205142376
      - -2.830530906989906
    - - 6.8208543235355386
      - -0.8028896547153915
      - -2.3839931323733587
  motion:
    mode: speed
    speed_m_s:
    - 1.0515860383083513
    - 0.0
    - -0.4775298371596809
    breaks_s:
    - 14.305675358464853
    - 18.525501719571153
  yaw:
    mode: fixed
    yaw_rad: 2.9258321398233624
wind:
  gusts:
  - start_s: 9.860624046894092
    duration_s: 1.6435486465668334
    peak_ned_m_s:
    - -1.0676330909172986
    - -2.469708972104007
    - -0.020570894891036362
  dryden:
    intensity_m_s: 0.22809591221479752
    length_scale_m: 100.0
  steady_ned_m_s:
  - -4.447140471923609
  - -1.0718530529191042
  - 0.2777110425917677
faults:
- kind: rotor_thrust_loss
  rotor_index: 2
  fraction: 0.0533176227336286
  start_s: 15.43468435231069
- kind: sensor_dropout
  sensor: position
  start_s: 3.4128336565805775
  end_s: 4.059305403929126
duration_s: 30.0
model_error:
  mass_scale: 1.0111413678638865
  inertia_scale: 0.8729280078522135
  arm_scale: 0.9806017350919698
vehicle_overrides:
  rotors:
    time_constant_s: 0.036864829941011784
    time_constant_down_s: 0.024200306468057833
  sensors:
    imu:
      gyro_noise_density_rad_s_rthz: 0.00013213761784214176
      gyro_bias_random_walk_rad_s2_rthz: 5.511502415848719e-05
      accel_noise_density_m_s2_rthz: 0.0035301175004518893
      accel_bias_random_walk_m_s3_rthz: 0.007333498672930557
    baro:
      alt_noise_std_m: 0.11508223027137639
    mag:
      heading_noise_std_rad: 0.005051297038134041
      field_noise_std_gauss: 0.0023370936478546394
    position_source: gps
    gps:
      pos_noise_std_m: 0.6186050197151278
      pos_noise_std_vertical_m: 1.1931390222877063
      vel_noise_std_m_s: 0.1323810422663214
start:
  pos_ned_m:
  - 2.122483478839472
  - 5.612737064573034
  - -2.505869919250105
  yaw_deg: 167.63783317560922
metrics_after_s: 5.0
seed: 1230963412
controller_profile: {preset: gps}
