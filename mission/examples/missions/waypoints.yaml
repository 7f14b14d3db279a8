# A waypoint mission as QGroundControl plans one: take off, four waypoints (stop 2 s at each),
# return to launch; no speed or controller item, so the vehicle's defaults fly it (GPI, at
# MPC_XY_CRUISE). `quadsitl mission convert waypoints.yaml waypoints.plan --global` for QGC.
items:
  - takeoff: {alt_m: 5}
  - waypoint: {ned_m: [10, 0], alt_m: 5, hold_s: 2}
  - waypoint: {ned_m: [10, 10], alt_m: 5, hold_s: 2}
  - waypoint: {ned_m: [0, 10], alt_m: 6, hold_s: 2}
  - waypoint: {ned_m: [0, 0], alt_m: 5, hold_s: 2}
  - rtl: {}
