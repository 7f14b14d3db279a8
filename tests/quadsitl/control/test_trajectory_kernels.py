"""The compiled trajectory kernel against its Python form, bit for bit (``==``)."""

from __future__ import annotations

import numpy as np
import pytest

from mission import analytic_trajectories as at
from quadsitl.control import trajectory_kernels
from quadsitl.kernels import compiled, jit_enabled

pytestmark = pytest.mark.skipif(not jit_enabled(), reason="numba is off (QUADSITL_JIT=0)")


def test_helix_kernel_equals_the_python_one_bit_for_bit() -> None:
    trajectory_kernels.install()
    kernel = compiled(at.helix_flat)
    assert kernel is not at.helix_flat and at.Kernels.helix is kernel
    rng = np.random.default_rng(11)
    for k in range(2000):
        ramp = 0.0 if k % 3 == 0 else float(rng.uniform(0.5, 8.0))
        # times before, inside and after the ramp, and the instant it ends
        t = ramp if k % 50 == 1 else float(rng.uniform(-0.5, 1.5 * max(ramp, 5.0)))
        args = (t, *(float(x) for x in rng.normal(size=3)), float(rng.uniform(0.2, 5.0)),
                float(rng.normal()), float(rng.normal() * 0.5), float(rng.uniform(-3.0, 3.0)), ramp,
                bool(k % 2), float(rng.uniform(-3.0, 3.0)))
        assert kernel(*args) == at.helix_flat(*args), args


@pytest.mark.parametrize("yaw", [None, 0.3])
def test_helix_sample_flies_the_same_through_either_kernel(yaw) -> None:
    # Helix.sample is the same FlatReference whichever kernel is installed (an integer centre
    # and radius from YAML included).
    h = at.Helix(center_ned_m=(1, -2, -3), radius_m=2, omega_rad_s=-0.8, climb_m_s=0.3,
                 ramp_s=4.0, yaw_rad=yaw)
    ts = [0.0, 0.001, 1.234, 3.999, 4.0, 7.5, 20.0]
    trajectory_kernels.install()
    fast = [h.sample(t) for t in ts]
    try:
        at.Kernels.use(at.helix_flat)
        assert [h.sample(t) for t in ts] == fast
    finally:
        trajectory_kernels.install()


def _splines():
    from mission.trajectory import point_to_point, through_waypoints

    rng = np.random.default_rng(5)
    pts = [tuple(float(c) for c in rng.uniform(-5.0, 5.0, 3)) for _ in range(7)]
    yield through_waypoints(pts, cruise_speed_m_s=2.0)
    yield through_waypoints(pts[:2], cruise_speed_m_s=1.5)
    yield point_to_point(pts[0], pts[1], max_speed_m_s=3.0, yaw_goal_rad=2.0)


def test_spline_kernel_equals_the_python_channels_bit_for_bit() -> None:
    import pickle

    from mission import trajectory as tr

    trajectory_kernels.install()
    kernel = tr.SplineKernels.sample
    assert kernel is not None and kernel is not tr.spline_sample
    for traj in _splines():
        # a plan made in a worker process arrives pickled: its packed channels too
        for t_ in (traj, pickle.loads(pickle.dumps(traj))):
            chans = (t_.x, t_.y, t_.z, t_.yaw)
            d = t_.duration_s
            for t in [0.0, d, *t_.knots_s, *np.linspace(-1.0, d + 1.0, 301).tolist()]:
                want = tuple(v for c in chans for v in c.eval(t))
                want = want[:18]  # ψ: value, rate, acceleration
                assert tr.spline_sample(t, *(c.packed for c in chans)) == want
                assert kernel(t, *(c.packed for c in chans)) == want
            try:
                fast = [t_.sample(t) for t in np.linspace(0.0, d, 97).tolist()]
                tr.SplineKernels.use(None)
                assert [t_.sample(t) for t in np.linspace(0.0, d, 97).tolist()] == fast
            finally:
                trajectory_kernels.install()
