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
