"""The compiled trajectory kernels, compiled at set-up (``quadsitl.kernels``): the helix's
flat outputs (circles, helices, take-off helices: ``mission.analytic_trajectories.Kernels``)
and the splines' sample (the commander's moves and missions, ``mission.trajectory``'s
``SplineKernels``).

``mission`` may not import numba, so its kernels are plain Python and are compiled here;
:func:`install` puts the compiled ones where ``Helix.sample`` calls them. With
``QUADSITL_JIT=0`` the Python kernels stay.
"""

from __future__ import annotations

from mission import analytic_trajectories as at, primitives, trajectory as tr
from quadsitl.kernels import callable_from_kernels, compiled, jit_enabled


def install() -> None:
    """Compile (or load from numba's cache) the trajectory kernels and let the trajectories
    use them."""
    if not jit_enabled():
        at.Kernels.use(at.helix_flat)
        tr.SplineKernels.use(None)
        return
    callable_from_kernels(primitives.smoothstep9, primitives.ramp_phase, at.heading_from_motion)
    at.Kernels.use(compiled(at.helix_flat, 0.5, 0.0, 0.0, -2.0, 2.0, 1.0, 0.1, 0.0, 1.0, True, 0.0,
                            one_signature=True))
    callable_from_kernels(tr.channel_eval)
    ch = tr.PolyChannel.constant(0.0, 1.0, 0.5).packed
    tr.SplineKernels.use(compiled(tr.spline_sample, 0.5, ch, ch, ch, ch, one_signature=True))
