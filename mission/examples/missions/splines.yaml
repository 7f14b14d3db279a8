# An open run of spline waypoints at 2 m/s, stopping 1 s at its end, then landing there; no
# controller item: GPI takes off and brings the vehicle to the path, TFL flies it, GPI lands.
items:
  - takeoff: {alt_m: 4}
  - speed: {kind: ground, m_s: 2}
  - spline: {ned_m: [0, 0], alt_m: 4}
  - spline: {ned_m: [8, -4], alt_m: 4}
  - spline: {ned_m: [16, 0], alt_m: 5}
  - spline: {ned_m: [12, 8], alt_m: 4}
  - spline: {ned_m: [4, 8], alt_m: 4, hold_s: 1}
  - land: {}
