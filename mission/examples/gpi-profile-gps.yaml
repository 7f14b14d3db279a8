# A GPI controller profile for GPS-grade position (Iris `gps`: 10 Hz, 0.5 m / 0.8 m noise,
# 100 ms latency). The paper's GPI feeds the raw position fix back with a 7th-order loop;
# with fixes this noisy and late that loop cannot be made both stable and useful (the
# defaults, tuned for motion capture, do not fly with it), so this profile feeds back the
# estimator's fused position instead (`position_feedback: filtered`, not the paper's
# structure) at 3 rad/s, re-anchoring the governor only beyond 2 m.
# Use as `controller_profile: gpi-profile-gps.yaml` in a scenario next to this file.
position_feedback: filtered
x: {omega_rad_s: 3.0, rolloff: 1, rolloff_rad_s: 20.0}
y: {omega_rad_s: 3.0, rolloff: 1, rolloff_rad_s: 20.0}
z: {omega_rad_s: 3.0, rolloff: 1, rolloff_rad_s: 20.0}
reanchor_error_m: 2.0
