# A helix for GPI: fly-through waypoints every 45° on 2 turns (radius 5 m, 3 m → 7 m),
# interpolated by the C⁸ degree-9 spline (no stops), facing the direction of travel.
items:
  - takeoff: {alt_m: 3}
  - controller: {name: gpi}
  - speed: {kind: ground, m_s: 2}
  - waypoint: {ned_m: [0.000, 0.000], alt_m: 3.000}
  - waypoint: {ned_m: [1.464, -3.536], alt_m: 3.250}
  - waypoint: {ned_m: [5.000, -5.000], alt_m: 3.500}
  - waypoint: {ned_m: [8.536, -3.536], alt_m: 3.750}
  - waypoint: {ned_m: [10.000, -0.000], alt_m: 4.000}
  - waypoint: {ned_m: [8.536, 3.536], alt_m: 4.250}
  - waypoint: {ned_m: [5.000, 5.000], alt_m: 4.500}
  - waypoint: {ned_m: [1.464, 3.536], alt_m: 4.750}
  - waypoint: {ned_m: [0.000, 0.000], alt_m: 5.000}
  - waypoint: {ned_m: [1.464, -3.536], alt_m: 5.250}
  - waypoint: {ned_m: [5.000, -5.000], alt_m: 5.500}
  - waypoint: {ned_m: [8.536, -3.536], alt_m: 5.750}
  - waypoint: {ned_m: [10.000, -0.000], alt_m: 6.000}
  - waypoint: {ned_m: [8.536, 3.536], alt_m: 6.250}
  - waypoint: {ned_m: [5.000, 5.000], alt_m: 6.500}
  - waypoint: {ned_m: [1.464, 3.536], alt_m: 6.750}
  - waypoint: {ned_m: [0.000, 0.000], alt_m: 7.000}
  - controller: {name: pid}
  - rtl: {}
