"""The compiled trajectory kernels (``mission.analytic_trajectories.Kernels``): the helix's
flat outputs (circles, helices, take-off helices), compiled at set-up (``quadsitl.kernels``).

``mission`` may not import numba, so its kernels are plain Python and are compiled here;
:func:`install` puts the compiled ones where ``Helix.sample`` calls them. With
``QUADSITL_JIT=0`` the Python kernels stay.
"""

from __future__ import annotations

from mission import analytic_trajectories as at
from mission import primitives
from quadsitl.kernels import callable_from_kernels, compiled, jit_enabled


def install() -> None:
    """Compile (or load from numba's cache) the trajectory kernels and let the trajectories
    use them."""
    if not jit_enabled():
        at.Kernels.use(at.helix_flat)
        return
    callable_from_kernels(primitives.smoothstep9, primitives.ramp_phase, at.heading_from_motion)
    at.Kernels.use(compiled(at.helix_flat, 0.5, 0.0, 0.0, -2.0, 2.0, 1.0, 0.1, 0.0, 1.0, True, 0.0,
                            one_signature=True))
