"""The whole-reference polyline drawn in the 3-D views (quadsitl.log.reference_polyline)."""

from __future__ import annotations

from types import SimpleNamespace

import numpy as np
import pytest

from mission.paths import Circle, Line, MotionCommand, MotionMode, PathReference, PiecewiseProfile
from quadsitl.log.reference_polyline import path_polyline, reference_polyline, trajectory_polyline

from .conftest import RADIUS_M, reference


class _CircleTrajectory:
    duration_s = 20.0

    def sample(self, t_s):
        return reference(t_s)


def test_trajectory_is_sampled_over_its_duration():
    pts = trajectory_polyline(_CircleTrajectory(), horizon_s=100.0, n=200)
    assert pts.shape == (200, 3)
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), RADIUS_M, atol=1e-12)
    np.testing.assert_allclose(pts[-1], reference(20.0).pos_ned_m, atol=1e-12)


def test_unbounded_line_is_cut_to_what_the_speed_profile_reaches():
    # 1 m/s for 10 s, then stop: from the start (s = 0) the vehicle reaches s = 10 m
    ref = PathReference(
        path=Line(origin_ned_m=(0.0, 0.0, -2.0), direction_ned=(1.0, 0.0, 0.0)),
        motion=MotionCommand(mode=MotionMode.SPEED, speed=PiecewiseProfile(breaks_s=(10.0,), values=(1.0, 0.0))),
    )
    pts = path_polyline(ref, start_pos_ned_m=(0.0, 0.5, -2.0), horizon_s=60.0)
    margin = 0.15 * 10.0 + 2.0
    assert pts[:, 0].min() == pytest.approx(-margin, abs=1.0)  # sampled every 0.5 m, start ±0.25
    assert pts[:, 0].max() == pytest.approx(10.0 + margin, abs=1.0)
    np.testing.assert_allclose(pts[:, 1:], [[0.0, -2.0]] * len(pts))


def test_reference_found_from_what_an_observer_sees():
    circle = PathReference(path=Circle(center_ned_m=(0.0, 0.0, -3.0), radius_m=4.0))
    es = SimpleNamespace(
        source=SimpleNamespace(),  # no trajectory: a path-following source
        last_setpoint=SimpleNamespace(ref=circle),
        truth=SimpleNamespace(pos_ned_m=(4.0, 0.0, -3.0)),
    )
    pts = reference_polyline(es, horizon_s=30.0)
    np.testing.assert_allclose(np.hypot(pts[:, 0], pts[:, 1]), 4.0, atol=1e-9)
    traj_es = SimpleNamespace(source=SimpleNamespace(trajectory=_CircleTrajectory()))
    assert reference_polyline(traj_es).shape[1] == 3
    assert reference_polyline(SimpleNamespace()) is None  # nothing to draw: no error
