# A 10 m waypoint square at 5 m: stop 1 s at each corner, then land. No controller item: the
# defaults fly it — GPI (QS_CTRL 3) on the legs, GPI (QS_CTRL_GND 3) for take-off and landing.
# quadsitl mission validate mission/examples/missions/square.yaml
items:
  - takeoff: {alt_m: 5}
  - speed: {kind: ground, m_s: 3}
  - waypoint: {ned_m: [10, 0], alt_m: 5, hold_s: 1}
  - waypoint: {ned_m: [10, 10], alt_m: 5, hold_s: 1}
  - waypoint: {ned_m: [0, 10], alt_m: 5, hold_s: 1}
  - waypoint: {ned_m: [0, 0], alt_m: 5, hold_s: 1}
  - land: {}
