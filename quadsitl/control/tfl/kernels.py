"""TFL's per-tick arithmetic as kernels, and their compiled forms (``quadsitl.kernels``).

- :func:`measure`: everything one step needs from the path at the projection λ: σ and its
  derivatives (``mission.paths.kernel.derivs``), the arc length S(λ) and the outputs, their
  Lie derivatives and D (``outputs.outputs``), in one call.
- :func:`solve4`: the decoupling solve u = D⁻¹(v − L_f⁴) (partial pivoting).

Plain Python on floats and tuples (the readable reference, run as it is with
``QUADSITL_JIT=0``); :func:`kernels` compiles them at set-up, with the path kernels
(``quadsitl.control.path_kernels``). Tests compare the compiled and the Python kernels on
many states.
"""

from __future__ import annotations

from mission.paths import kernel as pk
from quadsitl.control import path_kernels
from quadsitl.control.tfl import outputs as out
from quadsitl.kernels import callable_from_kernels, compiled, jit_enabled


def measure(data, unit_speed, lam0, g_lam, p, v, R, w, T, Tdot, m, grav, J, Jinv, yaw_mode, yaw_par,
            has_drag, drag, has_dist, dist):
    """``outputs.outputs`` at the projection ``lam0`` of ``p`` on the curve ``data``
    (``kernel_data``), and σ(λ₀): returns (outputs' 7-tuple, σ(λ₀))."""
    d = pk.derivs(data, lam0)
    s0 = lam0 if unit_speed else pk.arc_length(data, lam0)
    res = out.outputs(d, unit_speed, lam0, g_lam, s0, p, v, R, w, T, Tdot, m, grav, J, Jinv, yaw_mode,
                      yaw_par, has_drag, drag, has_dist, dist)
    return res, d[0]


def solve4(A, b):
    """Solve the 4×4 system A x = b (partial pivoting): (True, x), or (False, zeros) if it is
    (numerically) singular."""
    M = [[A[i][0], A[i][1], A[i][2], A[i][3], b[i]] for i in range(4)]
    scale = 0.0
    for i in range(4):
        for j in range(4):
            if abs(A[i][j]) > scale:
                scale = abs(A[i][j])
    tol = 1e-9 * (scale if scale != 0.0 else 1.0)
    for col in range(4):
        piv, best = col, abs(M[col][col])
        for r in range(col + 1, 4):
            if abs(M[r][col]) > best:
                piv, best = r, abs(M[r][col])
        if best < tol:
            return False, (0.0, 0.0, 0.0, 0.0)
        M[col], M[piv] = M[piv], M[col]
        pr = M[col]
        inv = 1.0 / pr[col]
        for r in range(col + 1, 4):
            row = M[r]
            f = row[col] * inv
            if f != 0.0:
                for k in range(col, 5):
                    row[k] -= f * pr[k]
    x = [0.0, 0.0, 0.0, 0.0]
    for r in range(3, -1, -1):
        row = M[r]
        acc = row[4]
        for k in range(r + 1, 4):
            acc -= row[k] * x[k]
        x[r] = acc / row[r]
    return True, (x[0], x[1], x[2], x[3])


_I3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


def kernels():
    """(measure, solve4, newton): compiled (once per process, cached on disk) where
    :func:`jit_enabled`, else the Python kernels. Also installs the compiled projection."""
    path_kernels.install()
    if not jit_enabled():
        return measure, solve4, pk.newton
    callable_from_kernels(out._mul, out._add, out._rsqrt, out._cross, out._to_body, out._drag_jet,
                          out._atan2_jet2, out._d_row, out.outputs, pk.yaw_profile)
    from mission.paths.projection import _Newton

    z3 = (0.0, 0.0, 0.0)
    warm = []
    for data, unit in ((path_kernels._WARM_CURVE.kernel_arrays, True), (path_kernels._WARM_POLY.kernel_arrays, False)):
        warm.append((data, unit, 0.5, 1.0, (1.0, 2.0, -2.0), (1.0, 0.0, 0.0), _I3, z3, 9.8, 0.0, 1.0, 9.8,
                     _I3, _I3, 2, (0.0, 0.0, 0.0, 0.0), True, (0.5, 0.5, 0.1), True, (0.1, 0.1, 0.1)))
    k_measure = compiled(measure, *warm[0])
    for args in warm[1:]:
        k_measure(*args)  # the other unit_speed specialisation (same types: no new one)
    eye4 = ((1.0, 0.0, 0.0, 0.0), (0.0, 1.0, 0.0, 0.0), (0.0, 0.0, 1.0, 0.0), (0.0, 0.0, 0.0, 1.0))
    k_solve = compiled(solve4, eye4, (1.0, 2.0, 3.0, 4.0))
    return k_measure, k_solve, _Newton.solve
