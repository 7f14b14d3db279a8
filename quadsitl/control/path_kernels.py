"""The compiled path kernels (``mission.paths.kernel``): σ and its derivatives, the
projection's Newton solve and the arc length, compiled at set-up (``quadsitl.kernels``).

``mission`` may not import numba, so its kernels are plain Python and are compiled here;
:func:`install` also hands the compiled Newton to ``mission.paths.projection.project``, so
every caller of ``project`` (TFL, the PID's path follower, the path metrics, the mission
runner) projects through it. With ``QUADSITL_JIT=0`` the Python kernels stay.
"""

from __future__ import annotations

from mission.paths import kernel as pk
from mission.paths.curves import Line, PolyGraph
from mission.paths.projection import use_newton
from quadsitl.kernels import callable_from_kernels, compiled, jit_enabled

_WARM_CURVE = Line(origin_ned_m=(0.0, 0.0, -1.0), direction_ned=(1.0, 0.0, 0.0))
_WARM_POLY = PolyGraph(coeffs=(0.0, 0.1), z_m=-1.0, x_range_m=(-2.0, 2.0))


class _Installed:
    """The path kernels in use (``install``): compiled, or the Python ones."""

    derivs = staticmethod(pk.derivs)
    arc_length = staticmethod(pk.arc_length)
    arrays = False


def install() -> None:
    """Compile (or load from numba's cache) the path kernels and let ``project`` use them."""
    if not jit_enabled():
        use_newton(pk.newton, arrays=False)
        _Installed.derivs, _Installed.arc_length = staticmethod(pk.derivs), staticmethod(pk.arc_length)
        _Installed.arrays = False
        return
    callable_from_kernels(pk._horner, pk.bisect, pk.derivs, pk._at, pk._speed, pk.newton, pk.arc_length)
    data = _WARM_CURVE.kernel_arrays
    use_newton(compiled(pk.newton, data, 0.1, 0.2, -1.0, 0.0, 12), arrays=True)
    _Installed.derivs = staticmethod(compiled(pk.derivs, data, 0.5))
    _Installed.arc_length = staticmethod(compiled(pk.arc_length, data, 0.5))
    _Installed.arrays = True


def kernel_arrays_or_data(curve) -> tuple:
    """The form of ``curve``'s data the installed kernels take."""
    return curve.kernel_arrays if _Installed.arrays else curve.kernel_data


def derivs(curve, lam: float) -> tuple:
    """(σ, …, σ⁽⁵⁾) at ``lam`` through the installed kernel (``curve.derivs(lam, 5)``)."""
    return _Installed.derivs(kernel_arrays_or_data(curve), float(lam))


def arc_length(curve, lam: float) -> float:
    """S(λ) through the installed kernel (``curve.arc_length(lam)``)."""
    return _Installed.arc_length(kernel_arrays_or_data(curve), float(lam))
