# A closed spline loop (last point = first) at 2 m/s, one lap, facing along the path: flown by
# TFL, as every spline run is by default (QS_CTRL 3); GPI takes off, reaches the path and lands.
items:
  - takeoff: {alt_m: 4}
  - speed: {kind: ground, m_s: 2}
  - spline: {ned_m: [0, 0], alt_m: 4}
  - spline: {ned_m: [8, -4], alt_m: 4}
  - spline: {ned_m: [16, 0], alt_m: 4}
  - spline: {ned_m: [12, 8], alt_m: 4}
  - spline: {ned_m: [4, 8], alt_m: 4}
  - spline: {ned_m: [0, 0], alt_m: 4}
  - rtl: {}
