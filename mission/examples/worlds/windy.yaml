# A world for `quadsitl up --world mission/examples/worlds/windy.yaml`: a breeze from the
# west with turbulence and one gust, a motor at 80 % thrust, and a GPS outage of 10 s.
# Sections as in a scenario file (quadsitl/scenario.py); times are seconds since boot.
wind:
  steady_ned_m_s: [0.0, 2.0, 0.0]      # the air moves east at 2 m/s
  gusts: [{start_s: 60, duration_s: 3, peak_ned_m_s: [0.0, 3.0, 0.0]}]
  dryden: {intensity_m_s: 0.5, length_scale_m: 50}
faults:
  - {kind: rotor_thrust_loss, rotor_index: 0, fraction: 0.2, start_s: 0}
  - {kind: sensor_dropout, sensor: position, start_s: 120, end_s: 130}
sensor_noise_scale: 1.0
