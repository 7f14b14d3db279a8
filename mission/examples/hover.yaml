# Take off from the ground and hold a hover 2 m up, with the baseline cascaded PID,
# on the realistic Iris profile with its sensor noise and a light steady wind.
name: hover
vehicle: iris
controller: pid
start: {pos_ned_m: [0.0, 0.0, 0.0], yaw_deg: 0.0}
reference: {kind: hover, pos_ned_m: [0.0, 0.0, -2.0]}
wind: {steady_ned_m_s: [1.0, 0.5, 0.0]}
duration_s: 20.0
seed: 1
metrics_after_s: 8.0
