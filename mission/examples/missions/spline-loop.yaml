# A closed spline loop (last point = first) flown by TFL at 2 m/s, one lap, facing along the path.
items:
  - takeoff: {alt_m: 4}
  - controller: {name: tfl}
  - speed: {kind: ground, m_s: 2}
  - spline: {ned_m: [0, 0], alt_m: 4}
  - spline: {ned_m: [8, -4], alt_m: 4}
  - spline: {ned_m: [16, 0], alt_m: 4}
  - spline: {ned_m: [12, 8], alt_m: 4}
  - spline: {ned_m: [4, 8], alt_m: 4}
  - spline: {ned_m: [0, 0], alt_m: 4}
  - rtl: {}
