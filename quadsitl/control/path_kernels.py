"""The compiled path kernels (``mission.paths.kernel``): σ and its derivatives, the
projection's Newton solve and the arc length, compiled at set-up (``quadsitl.kernels``).

``mission`` may not import numba, so its kernels are plain Python and are compiled here;
:func:`install` also hands the compiled Newton to ``mission.paths.projection.project``, so
every caller of ``project`` (TFL, the PID's path follower, the path metrics, the mission
runner) projects through it, and the curves' ``arc_length`` runs compiled too. With ``QUADSITL_JIT=0`` the Python kernels stay.
"""

from __future__ import annotations

from mission.paths import kernel as pk
from mission.paths.curves import Line, PolyGraph
from mission.paths.kernel import Installed
from quadsitl.kernels import callable_from_kernels, compiled, jit_enabled

_WARM_CURVE = Line(origin_ned_m=(0.0, 0.0, -1.0), direction_ned=(1.0, 0.0, 0.0))
_WARM_POLY = PolyGraph(coeffs=(0.0, 0.1), z_m=-1.0, x_range_m=(-2.0, 2.0))


def install() -> None:
    """Compile (or load from numba's cache) the path kernels and let ``project`` and the
    curves' ``arc_length`` use them (``mission.paths.kernel.Installed``)."""
    if not jit_enabled():
        Installed.use(pk.newton, pk.derivs, pk.arc_length, arrays=False)
        return
    callable_from_kernels(pk._horner, pk.bisect, pk.derivs, pk._at, pk._speed, pk.newton, pk.arc_length)
    data = _WARM_CURVE.kernel_arrays
    Installed.use(compiled(pk.newton, data, 0.1, 0.2, -1.0, 0.0, 12), compiled(pk.derivs, data, 0.5),
                  compiled(pk.arc_length, data, 0.5), arrays=True)


def derivs(curve, lam: float) -> tuple:
    """(σ, …, σ⁽⁵⁾) at ``lam`` through the installed kernel (``curve.derivs(lam, 5)``)."""
    return Installed.derivs(Installed.data(curve), float(lam))
