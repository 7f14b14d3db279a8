# The GPI controller profile for GPS-grade position fixes (Iris `gps`: 10 Hz, 0.5 m / 0.8 m
# noise, 100 ms latency): the `gps` preset of quadsitl/control/gpi/__init__.py (the estimator's
# fused position fed back at 3 rad/s — not the paper's raw-output structure, which does not
# fly on fixes this noisy and late). The daemon uses the same preset whenever the vehicle's
# position source is GPS. Other keys given here override the preset's.
# Use as `controller_profile: gpi-profile-gps.yaml` in a scenario next to this file.
preset: gps
