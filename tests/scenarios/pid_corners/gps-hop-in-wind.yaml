# PID envelope corner, from the 250-sample envelope campaign's row 888 (trajectories-gps
# sample 194), where the PID flew away (21.9 m RMS, 34 m max) without touching the ground: a
# waypoint run on GPS (0.30 m / 0.52 m noise) in a 4.9 m/s steady wind with Dryden
# turbulence and a gust at 14.4 s, rotor 3 1.6 % weak from 5.9 s, and a 0.25 s position fix
# dropout at 9.3 s. Before the 2 s take-off delay ends the PID hops off the ground, the wind
# tilts it up to 28°, and it touches down tilted twice (1.5 s, 1.8 s); the ground levels it
# without the gyro seeing the rotation, and the attitude estimate was left 17° off. The
# velocity the tilt dragged off then carried a_kin (the Mahony reference) with it, so the
# error was never levelled out: fixes gated, 14 resets, until 13.8 s.
name: pid-gps-hop-in-wind
vehicle: iris
sensor_noise: true
controller: pid
reference:
  kind: sequence
  segments:
  - kind: waypoints
    points_ned_m:
    - - 0.0
      - 0.0
      - 0.0
    - - 0.0
      - 0.0
      - -4.257298756969257
    segment_s:
    - 4.0
    yaw_rad: -0.30281561577452054
    delay_s: 2.0
  - kind: waypoints
    points_ned_m:
    - - 0.0
      - 0.0
      - -4.257298756969257
    - - 3.9504296954035816
      - 1.5581556413983133
      - -5.816819692035686
    - - 0.7846165747713592
      - 3.430931318978324
      - -2.4704440983096823
    - - -9.349879929276078
      - -2.9922745350490043
      - -4.539161856007846
    - - -4.190073661043526
      - 1.6768804611815078
      - -4.188126682540474
    - - -0.1562434875857619
      - 0.7797953486716107
      - -4.944911501691479
    - - -0.4824949815195101
      - -8.034545315235
      - -3.2710822911458846
    segment_s:
    - 4.463150811273689
    - 4.905917212960822
    - 12.012045690061258
    - 6.874032933429401
    - 4.144670972778277
    - 8.857194984396056
    yaw_rad: -0.30281561577452054
wind:
  gusts:
  - start_s: 14.437095011959912
    duration_s: 2.154415598667461
    peak_ned_m_s:
    - 0.720057867333962
    - 0.49557910414952394
    - 0.4102849547180032
  dryden:
    intensity_m_s: 0.2004085980172795
    length_scale_m: 100.0
  steady_ned_m_s:
  - -4.074978358856723
  - 2.7180515852492535
  - 0.13408109912552035
faults:
- kind: rotor_thrust_loss
  rotor_index: 3
  fraction: 0.015625877432070945
  start_s: 5.884366239354115
- kind: sensor_dropout
  sensor: position
  start_s: 9.312110518615903
  end_s: 9.565968580925393
duration_s: 25.0
model_error:
  mass_scale: 1.042901912432885
  inertia_scale: 1.0168745415418805
  arm_scale: 1.0130820394488396
vehicle_overrides:
  rotors:
    time_constant_s: 0.018679692021735462
    time_constant_down_s: 0.050153816545576414
  sensors:
    imu:
      gyro_noise_density_rad_s_rthz: 9.679040724315359e-05
      gyro_bias_random_walk_rad_s2_rthz: 2.221272492708258e-05
      accel_noise_density_m_s2_rthz: 0.002455310169986178
      accel_bias_random_walk_m_s3_rthz: 0.005715026813649729
    baro:
      alt_noise_std_m: 0.1236981064215339
    mag:
      heading_noise_std_rad: 0.0074899717878720564
      field_noise_std_gauss: 0.006730985625574177
    position_source: gps
    gps:
      pos_noise_std_m: 0.29601753487670157
      pos_noise_std_vertical_m: 0.5157709455650199
      vel_noise_std_m_s: 0.10044292922078493
start:
  pos_ned_m:
  - 0.0
  - 0.0
  - 0.0
  yaw_deg: -17.35005675453518
metrics_after_s: 8.0
seed: 1395853738

