# The TFL paper's scenario (Akhtar, Waslander, Nielsen 2012, §VI): a quartic path at 3 m,
# y = −0.6x + 0.11x² − 0.006x³ + 0.0001x⁴ (through spline waypoints every 2.5 m), flown by TFL
# with the speed profile η12_ref = 1 m/s for 20 s, 0 for 20 s (stop), then −1 m/s (reverse
# back to the start), and the yaw profile ψ_ref = sin λ (amplitude 1 rad, 1 rad/m).
items:
  - takeoff: {alt_m: 3}
  - controller: {name: tfl}
  - speed_profile: {m_s: 1, duration_s: 20}
  - speed_profile: {m_s: 0, duration_s: 20}
  - speed_profile: {m_s: -1}
  - yaw_profile: {kind: sine, offset_deg: 0, amplitude_deg: 57.2957795131, wavenumber_rad_m: 1}
  - spline: {ned_m: [0.0000, 0.0000], alt_m: 3}
  - spline: {ned_m: [2.5000, -0.9023], alt_m: 3}
  - spline: {ned_m: [5.0000, -0.9375], alt_m: 3}
  - spline: {ned_m: [7.5000, -0.5273], alt_m: 3}
  - spline: {ned_m: [10.0000, 0.0000], alt_m: 3}
  - spline: {ned_m: [12.5000, 0.4102], alt_m: 3}
  - spline: {ned_m: [15.0000, 0.5625], alt_m: 3}
  - spline: {ned_m: [17.5000, 0.4102], alt_m: 3}
  - spline: {ned_m: [20.0000, 0.0000], alt_m: 3}
  - spline: {ned_m: [22.5000, -0.5273], alt_m: 3}
  - spline: {ned_m: [25.0000, -0.9375], alt_m: 3}
  - spline: {ned_m: [27.5000, -0.9023], alt_m: 3}
  - spline: {ned_m: [30.0000, 0.0000], alt_m: 3}
  - land: {}
