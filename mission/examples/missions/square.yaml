# A 10 m waypoint square at 5 m, flown by GPI: stop 1 s at each corner, then land.
# Take-off and landing stay with the default controller (QS_CTRL): GPI engages in the air.
# quadsitl mission validate mission/examples/missions/square.yaml
items:
  - takeoff: {alt_m: 5}
  - controller: {name: gpi}
  - speed: {kind: ground, m_s: 3}
  - waypoint: {ned_m: [10, 0], alt_m: 5, hold_s: 1}
  - waypoint: {ned_m: [10, 10], alt_m: 5, hold_s: 1}
  - waypoint: {ned_m: [0, 10], alt_m: 5, hold_s: 1}
  - waypoint: {ned_m: [0, 0], alt_m: 5, hold_s: 1}
  - controller: {name: pid}
  - land: {}
