# A circle path for TFL (MAV_CMD_USER_1): centre 5 m north of home, radius 5 m, 2 turns
# clockwise seen from above at 2 m/s, starting due south of the centre (above home).
items:
  - takeoff: {alt_m: 3}
  - speed: {kind: ground, m_s: 2}
  - circle: {ned_m: [5, 0], alt_m: 3, radius_m: 5, direction: cw, turns: 2, start_bearing_deg: 180}
  - land: {}
