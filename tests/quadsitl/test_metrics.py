"""Crash rules of ``quadsitl fly`` (the envelope's "what flies means")."""

import math

from quadsitl.metrics import CrashLimits, crash_reason

LEVEL = (1.0, 0.0, 0.0, 0.0)


def test_a_vehicle_inside_the_box_level_and_slow_has_not_crashed():
    assert crash_reason(CrashLimits(), LEVEL, 1.0, (49.9, -49.9, -49.9)) is None


def test_leaving_the_box_on_any_axis_is_a_crash():
    for pos in ((50.1, 0.0, 0.0), (0.0, -50.1, 0.0), (0.0, 0.0, -50.1)):
        reason = crash_reason(CrashLimits(), LEVEL, 0.0, pos)
        assert reason is not None and reason.startswith("left the 100 m box"), pos
    assert crash_reason(CrashLimits(box_side_m=20.0), LEVEL, 0.0, (10.5, 0.0, 0.0)) is not None


def test_impact_and_tilt_limits():
    assert crash_reason(CrashLimits(), LEVEL, 3.1) == "ground impact at 3.10 m/s"
    half = math.radians(100.0) / 2  # 100° about x: beyond the 90° limit
    rolled = (math.cos(half), math.sin(half), 0.0, 0.0)
    assert "tilt 100°" in crash_reason(CrashLimits(), rolled, 0.0)
