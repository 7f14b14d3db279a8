"""TFL's per-tick arithmetic as kernels, and their compiled forms (``quadsitl.kernels``).

- :func:`measure`: everything one step needs from the path at the projection λ: σ and its
  derivatives (``mission.paths.kernel.derivs``), the arc length S(λ) and the outputs, their
  Lie derivatives and D (``outputs.outputs``), in one call.
- :func:`solve4`: the decoupling solve u = D⁻¹(v − L_f⁴) (partial pivoting).
- :func:`laws`: the rest of one step after the projection: ``measure``, the auxiliary laws
  (18)–(20) in nested form, the feedback (17), the rotor-feasibility scaling, the
  integrators, the prefilters, the dynamic extension (7) and the disturbance observer. The
  controller's state lives in one flat float sequence (``st``, slots below) and its
  constants in two (``C``, ``G``, built once by the controller): no object per tick.

- :func:`tfl_step`: one whole step in one call (the warm projection and its guards, or the
  controller's projection; then ``laws``).
- :func:`arena_step`: ``tfl_step`` on one array (the arena: the curve's data, the path's
  scalars, the yaw command, ``C``, ``G`` and ``st``), the compiled entry the controller
  calls: numba unboxes one array per call instead of the curve's six, ``C``, ``G`` and ``st``
  (≈ 3 µs of a 5.7 µs call, measured), the same floats in the same arithmetic.

Plain Python on floats and tuples (the readable reference, run as it is with
``QUADSITL_JIT=0``); :func:`kernels` compiles ``arena_step`` at set-up, with the path kernels
(``quadsitl.control.path_kernels``). Tests compare the compiled and the Python kernels on
many states.

numba's disk cache checks only the file of the compiled entry (this one) for changes, not
its callees' (``outputs``, ``config.nested``, ``mission.paths.kernel``): after editing one
of those, touch this file (or delete its ``__pycache__/*.nbi``), or the old compiled code
loads. The compiled-vs-Python tests fail when that happens.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from firmware_sim.rotations import quat_to_dcm
from mission.paths import kernel as pk
from quadsitl.control import path_kernels
from quadsitl.control.tfl import outputs as out
from quadsitl.control.tfl.config import nested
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


# ---- the state ``st``: slots
Z1, Z2, IX1, IX2, IETA, IYAW = 0, 1, 2, 3, 4, 5  # ζ₁, ζ₂ and the integrators ∫ξ₁, ∫ξ₂, ∫η, ∫π₂
XREF = 6  # the transverse entry references (ξⱼ*, ξ̇ⱼ*, ξ̈ⱼ*, ξ⃛ⱼ*), j = 1, 2: 8 slots
XREF_OK = 14  # 1.0 while they are seeded
FILT = 15  # the along-path prefilter's state (up to 4 slots)
VHAT, VHAT_OK, DHAT = 19, 22, 23  # observer: v̂ (3), whether it runs (1.0), d̂ (3)
STATE_LEN = 26

# ---- the constants ``C``: slots
C_M, C_G, C_TMIN, C_TMAX, C_LEAD = 0, 1, 2, 3, 4  # mass, gravity, ζ₁ limits, rotor-lag lead τ_r (0: off)
C_CLIP, C_WE, C_WF, C_WO, C_DLIM = 5, 6, 7, 8, 9  # transverse clip, entry / motion filter, observer, d̂ clamp
C_DRAG = 10  # 1.0 with the drag model, then K (3)
C_ECOEF = 14  # the entry filter's (s + w)⁴ coefficients (4)
C_FCOEF = 18  # the motion prefilter's (s + w)ⁿ coefficients: n = 2 at 18, 3 at 20, 4 at 23
C_WFN = 25  # w_f²,  w_f³, w_f⁴ at 27, 28, 29 (slot 25 + n)
C_J, C_JINV = 30, 39  # the inertia and its inverse, row by row (9 each)
C_TUBE, C_TILT, C_GMARGIN = 48, 49, 50  # tube radius, singular tilt, the projection's G margin
C_NROT = 51  # the number of rotors, then the mixer rows (4 each) and the rotor limits (lo, hi)
C_MIX = 52

# ---- the chains ``G``: one row each; columns
G_TRANSVERSE, G_YAW = 0, 4  # rows; the along-path chain of a motion mode is row 1 + its first order
G_N, G_INT, G_ILIM, G_K, G_RATIO, G_LIM = 0, 1, 2, 3, 8, 13  # len(k), integral, clamp, k (5), ratio (5), clips (5)
G_COLS = 18

RESULT_LEN = 17
OK, SATURATED_ROTORS, SATURATED_THRUST, DEGRADED, SINGULAR = 0, 1, 2, 3, 4  # ``laws`` status codes


def model_accel(z1, m, grav, has_drag, K, v, R):
    """The model's acceleration at thrust ζ₁, NED: g e₃ − (ζ₁/m) b₃ − R K Rᵀ v."""
    tm = z1 / m
    a0, a1, a2 = -tm * R[0][2], -tm * R[1][2], grav - tm * R[2][2]
    if has_drag:  # − R K Rᵀ v, with Rᵀv = v_b
        vb0 = R[0][0] * v[0] + R[1][0] * v[1] + R[2][0] * v[2]
        vb1 = R[0][1] * v[0] + R[1][1] * v[1] + R[2][1] * v[2]
        vb2 = R[0][2] * v[0] + R[1][2] * v[1] + R[2][2] * v[2]
        a0 -= R[0][0] * K[0] * vb0 + R[0][1] * K[1] * vb1 + R[0][2] * K[2] * vb2
        a1 -= R[1][0] * K[0] * vb0 + R[1][1] * K[1] * vb1 + R[1][2] * K[2] * vb2
        a2 -= R[2][0] * K[0] * vb0 + R[2][1] * K[1] * vb1 + R[2][2] * K[2] * vb2
    return a0, a1, a2


def _clamp(x, lo, hi):
    return min(max(x, lo), hi)


def _chain(G, row, errs, n):
    """The nested law (``config.nested``) of chain ``row`` on ``errs`` = (∫e₀, e₀, …, e_{n−1}):
    the integral counts where the chain has integral action."""
    g = G[row]
    start = 0 if g[G_INT] > 0.5 else 1
    k_top = g[G_K + int(g[G_N]) - 1]
    return nested(k_top, g[G_RATIO:G_RATIO + 5], errs, start, n + 1 - start, g[G_LIM:G_LIM + 5])[0]


def _rotor_thrusts(C, thrust, u):
    n = int(C[C_NROT])
    f = [0.0] * n
    for i in range(n):
        o = C_MIX + 4 * i
        f[i] = C[o] * thrust + C[o + 1] * u[1] + C[o + 2] * u[2] + C[o + 3] * u[3]
    return f


def _feasible(C, f):
    n = int(C[C_NROT])
    lim = C_MIX + 4 * n
    for i in range(n):
        if not (C[lim + 2 * i] - 1e-9 <= f[i] <= C[lim + 2 * i + 1] + 1e-9):
            return False
    return True


def _max_alpha(C, f0, f1):
    """Largest α ∈ [0, 1] with f0 + α(f1 − f0) inside every rotor's limits (0 if none)."""
    n = int(C[C_NROT])
    lim = C_MIX + 4 * n
    alpha = 1.0
    for i in range(n):
        a, b, lo, hi = f0[i], f1[i], C[lim + 2 * i], C[lim + 2 * i + 1]
        d = b - a
        if d > 0.0 and b > hi:
            alpha = min(alpha, max(0.0, (hi - a) / d))
        elif d < 0.0 and b < lo:
            alpha = min(alpha, max(0.0, (lo - a) / d))
    return alpha


def _mat3(C, o):
    return ((C[o], C[o + 1], C[o + 2]), (C[o + 3], C[o + 4], C[o + 5]), (C[o + 6], C[o + 7], C[o + 8]))


def laws(data, unit_speed, lam, g_lam, p, v, R, w, yaw_mode, yaw_par, first, value, reset_filter,
         degraded, dt, C, G, st):
    """One TFL step after the projection (see the module docstring). ``first``: the motion
    mode's lowest order (0 point, 1 speed, 2 acceleration), ``value`` its reference;
    ``reset_filter``: (re)start the prefilter where the vehicle is (a new mode); ``degraded``:
    the projection is out of the tube. Updates ``st``; returns (status code, α, thrust,
    τ (3), ξ₁, ξ₂, η₁₁, η₁₂, η₁₃, ψ, f, the prefiltered speed reference, σ(λ) (3))."""
    z1, z2 = st[Z1], st[Z2]
    has_drag = C[C_DRAG] > 0.5
    K = (C[C_DRAG + 1], C[C_DRAG + 2], C[C_DRAG + 3])
    wo = C[C_WO]
    dh = (st[DHAT], st[DHAT + 1], st[DHAT + 2])
    res, sig = measure(data, unit_speed, lam, g_lam, p, v, R, w, z1, z2, C[C_M], C[C_G], _mat3(C, C_J), _mat3(C, C_JINV),
                       yaw_mode, yaw_par, has_drag, K, wo > 0.0, dh)
    xi1, xi2, eta1, eta2, lf4, D, extra = res
    n = 4 - first  # the along-path chain's length
    if reset_filter:  # bumpless: the prefilter starts where the vehicle is
        st[IETA] = 0.0
        for i in range(n):
            st[FILT + i] = eta1[first + i]
    # ---- auxiliary controllers (eqs. 18–20); see ``TflController.step`` for the why of each
    clip, we = C[C_CLIP], C[C_WE]
    if st[XREF_OK] < 0.5:  # the entry references start at the vehicle's offset, at rest
        st[XREF_OK] = 1.0
        for i in range(8):
            st[XREF + i] = 0.0
        st[XREF] = xi1[0] if we > 0.0 else 0.0
        st[XREF + 4] = xi2[0] if we > 0.0 else 0.0
    vv = [0.0, 0.0, 0.0, 0.0]
    xtop = [0.0, 0.0]
    xerr = [0.0, 0.0]
    for j in range(2):
        xi = xi1 if j == 0 else xi2
        r = XREF + 4 * j
        if we > 0.0:
            acc = 0.0
            for i in range(4):
                acc += C[C_ECOEF + i] * st[r + i]
            xtop[j] = -acc
        e0 = _clamp(xi[0] - st[r], -clip, clip)
        xerr[j] = e0
        errs = [st[IX1 + j], e0, xi[1] - st[r + 1], xi[2] - st[r + 2], xi[3] - st[r + 3]]
        vv[j] = xtop[j] + _chain(G, G_TRANSVERSE, errs, 4)
    # along the path (eq. 19) behind the prefilter (s + w)ⁿ
    wf = C[C_WF]
    fc = C_FCOEF + (n * (n - 1)) // 2 - 1  # n = 2 → 18, 3 → 20, 4 → 23
    top = 0.0
    if wf > 0.0:
        acc = 0.0
        for i in range(n):
            acc += C[fc + i] * st[FILT + i]
        top = C[C_WFN + n] * value - acc
        refs = [st[FILT + i] for i in range(n)]
    else:
        refs = [value] + [0.0] * (n - 1)
    err = [0.0] * (n + 1)  # (∫e₀, e₀, …)
    err[0] = st[IETA]
    for i in range(n):
        err[1 + i] = eta1[first + i] - refs[i]
    vv[2] = top + _chain(G, 1 + first, err, n)
    vv[3] = _chain(G, G_YAW, [st[IYAW], eta2[0], eta2[1]], 2)
    # ---- feedback (17)
    solved, u = solve4(D, (vv[0] - lf4[0], vv[1] - lf4[1], vv[2] - lf4[2], vv[3] - lf4[3]))
    psi, f = extra[0], extra[1]
    if not solved:
        return (float(SINGULAR), 0.0, 0.0, 0.0, 0.0, 0.0, xi1[0], xi2[0], eta1[0], eta1[1], eta1[2], psi, f,
                0.0, sig[0], sig[1], sig[2])
    thrust = z1 + C[C_LEAD] * z2
    status, alpha = OK, 1.0
    f_full = _rotor_thrusts(C, thrust, u)
    if not _feasible(C, f_full):  # scale the auxiliary inputs v → αv into the rotors' limits
        u0 = solve4(D, (-lf4[0], -lf4[1], -lf4[2], -lf4[3]))[1]
        alpha = _max_alpha(C, _rotor_thrusts(C, thrust, u0), f_full)
        u = (u0[0] + alpha * (u[0] - u0[0]), u0[1] + alpha * (u[1] - u0[1]), u0[2] + alpha * (u[2] - u0[2]),
             u0[3] + alpha * (u[3] - u0[3]))
        status = SATURATED_ROTORS
    if degraded and status == OK:
        status = DEGRADED
    # ---- integrators (frozen while saturated: anti-windup) and the dynamic extension (7)
    if status == OK:
        lim = G[G_TRANSVERSE][G_ILIM]
        st[IX1] = _clamp(st[IX1] + xerr[0] * dt, -lim, lim)
        st[IX2] = _clamp(st[IX2] + xerr[1] * dt, -lim, lim)
        lim = G[1 + first][G_ILIM]
        st[IETA] = _clamp(st[IETA] + err[1] * dt, -lim, lim)
        lim = G[G_YAW][G_ILIM]
        st[IYAW] = _clamp(st[IYAW] + eta2[0] * dt, -lim, lim)
    if wf > 0.0:
        for i in range(n - 1):
            st[FILT + i] += st[FILT + i + 1] * dt
        st[FILT + n - 1] += top * dt
    if we > 0.0:
        for j in range(2):
            r = XREF + 4 * j
            st[r] += st[r + 1] * dt
            st[r + 1] += st[r + 2] * dt
            st[r + 2] += st[r + 3] * dt
            st[r + 3] += xtop[j] * dt
    nz1 = z1 + z2 * dt + 0.5 * u[0] * dt * dt
    nz2 = z2 + u[0] * dt
    tmin, tmax = C[C_TMIN], C[C_TMAX]
    if nz1 < tmin or nz1 > tmax:
        nz1 = _clamp(nz1, tmin, tmax)
        nz2 = 0.0
        if status == OK:
            status = SATURATED_THRUST
    # ---- the disturbance observer, with the thrust ζ₁ this step asked for
    if wo > 0.0:
        if st[VHAT_OK] < 0.5:
            st[VHAT_OK] = 1.0
            st[VHAT], st[VHAT + 1], st[VHAT + 2] = v[0], v[1], v[2]
        else:
            a = model_accel(z1, C[C_M], C[C_G], has_drag, K, v, R)
            dlim = C[C_DLIM]
            for i in range(3):
                r = v[i] - st[VHAT + i]
                st[VHAT + i] += (a[i] + st[DHAT + i] + 2.0 * wo * r) * dt
                st[DHAT + i] = _clamp(st[DHAT + i] + wo * wo * r * dt, -dlim, dlim)
    st[Z1], st[Z2] = nz1, nz2
    shaped = eta1[1]  # the prefiltered speed reference, after this step's prefilter update
    if first <= 1:
        shaped = st[FILT + 1 - first] if wf > 0.0 else refs[1 - first]
    return (float(status), alpha, thrust, u[1], u[2], u[3], xi1[0], xi2[0], eta1[0], eta1[1], eta1[2], psi, f,
            shaped, sig[0], sig[1], sig[2])


BAIL = -1.0  # ``tfl_step``: not for the fast path, take the controller's full step


def tfl_step(data, unit_speed, closed, lo, hi, lam0, g0, dist0, out0, warm, p, v, q, w, yaw_mode, yaw_par,
             first, value, new_mode, dt, C, G, st):
    """One TFL step in one call, from the attitude on: R from ``q``, then either

    - ``warm``: the projection by Newton from ``lam0``, the singular-tilt and
      centre-of-curvature guards (the engaged controller's step), or
    - not ``warm``: the projection the controller made (λ ``lam0``, G_λ ``g0``, distance
      ``dist0``, ``out0`` out of the tube) after its own guards,

    then the stop past the ends of an open path and :func:`laws`. Returns ``laws``'s tuple and
    (λ, distance, G_λ, |σ′|²); or (``BAIL``, …) *before changing anything* when the warm
    Newton fails or a guard trips: the controller's full step then decides (hold, global
    search), exactly as it would have from the start. Compiled through :func:`arena_step`,
    the controller's only compiled entry (one compilation: each entry compiles its callees
    again)."""
    R = quat_to_dcm(q)
    lam, dist, g_lam, sp2, degraded = lam0, dist0, g0, 0.0, out0
    if warm:
        tilt = math.acos(max(-1.0, min(1.0, R[2][2])))
        lam, dist, g_lam, ok, sp2 = pk.newton(data, p[0], p[1], p[2], lam0, 12)
        if tilt > C[C_TILT] or not ok or g_lam <= C[C_GMARGIN] * sp2:
            return (BAIL, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                    lam, dist, g_lam, sp2)  # RESULT_LEN + 4
        degraded = dist > C[C_TUBE]
    if first == 1 and not closed and ((lam >= hi and value > 0.0) or (lam <= lo and value < 0.0)):
        value = 0.0  # SPEED: stop past the ends of an open path
    r = laws(data, unit_speed, lam, g_lam, p, v, R, w, yaw_mode, yaw_par, first, value, new_mode, degraded, dt,
             C, G, st)
    return r + (lam, dist, g_lam, sp2)


# ---- the compiled step's one array ``A`` (``arena_step``): what stays the same from one step
# to the next, in one float64 array, so that a call unboxes one array instead of the curve's
# six, C, G and st: the path's scalars and the yaw command, the offsets below, then C, G
# (row by row), st and the curve's data. The controller's ``_C``, ``_G`` and ``_st`` are
# views of it (its full step and its fast one share the state).
A_KIND, A_UNIT, A_CLOSED, A_LO, A_HI = 0, 1, 2, 3, 4  # the curve's kind, unit speed, closed, param_range
A_YAW = 5  # the yaw command's code, then its 4 parameters (``outputs.yaw_code``)
A_NC = 10  # len(C)
A_DATA = 11  # where each of the curve's 6 arrays starts, and where the last ends (7 slots)
A_HEAD = 18  # C starts here; G at A_HEAD + len(C), st after it, the curve's data after st


def arena_layout(nc: int) -> tuple[int, int, int]:
    """Where G, st and the curve's data start in an arena whose C has ``nc`` floats."""
    g = A_HEAD + nc
    s = g + 5 * G_COLS
    return g, s, s + STATE_LEN


def arena_load_path(A, data, unit_speed, closed, lo, hi) -> None:
    """Write a curve (its ``kernel_data`` or ``kernel_arrays``) into ``A``, which must have
    room for it (``arena_size``)."""
    o = arena_layout(int(A[A_NC]))[2]
    A[A_KIND], A[A_UNIT], A[A_CLOSED], A[A_LO], A[A_HI] = data[0], float(unit_speed), float(closed), lo, hi
    for i in range(6):
        x = data[1 + i]
        A[A_DATA + i] = o
        A[o:o + len(x)] = x
        o += len(x)
    A[A_DATA + 6] = o


def arena_size(nc: int, data) -> int:
    return arena_layout(nc)[2] + sum(len(x) for x in data[1:])


def arena_step(A, lam0, g0, dist0, out0, warm, p, v, q, w, first, value, new_mode, dt):
    """:func:`tfl_step` on the arena ``A`` (its curve, path scalars, yaw command, C, G and st;
    st updated in place): the same arithmetic on the same floats, the same result."""
    nc = int(A[A_NC])
    g, s, _ = arena_layout(nc)
    o = A_DATA
    data = (int(A[A_KIND]), A[int(A[o]):int(A[o + 1])], A[int(A[o + 1]):int(A[o + 2])],
            A[int(A[o + 2]):int(A[o + 3])], A[int(A[o + 3]):int(A[o + 4])], A[int(A[o + 4]):int(A[o + 5])],
            A[int(A[o + 5]):int(A[o + 6])])
    yaw_par = (A[A_YAW + 1], A[A_YAW + 2], A[A_YAW + 3], A[A_YAW + 4])
    return tfl_step(data, A[A_UNIT] > 0.5, A[A_CLOSED] > 0.5, A[A_LO], A[A_HI], lam0, g0, dist0, out0, warm,
                    p, v, q, w, int(A[A_YAW]), yaw_par, first, value, new_mode, dt, A[A_HEAD:g],
                    A[g:s].reshape((5, G_COLS)), A[s:s + STATE_LEN])


_I3 = ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0), (0.0, 0.0, 1.0))


@dataclass(frozen=True, slots=True)
class Kernels:
    """The TFL kernels a process flies with: compiled, or the Python ones."""

    step: Callable  # ``tfl_step``: the Python one (``QUADSITL_JIT=0``)
    newton: Callable  # ``mission.paths.kernel.newton``
    arena_step: Callable | None  # ``arena_step`` compiled: the controller's step where it is


_CACHE: dict[bool, Kernels] = {}


def warm_arena(data, unit_speed: bool, closed: bool, lo: float, hi: float) -> np.ndarray:
    """An arena for the warm-up calls: a 4-rotor unit vehicle with unit gains, on ``data``."""
    nc = C_MIX + 6 * 4
    A = np.zeros(arena_size(nc, data))
    A[A_NC] = nc
    C = A[A_HEAD:A_HEAD + nc]
    C[C_M], C[C_G], C[C_TMAX], C[C_NROT] = 1.0, 9.8, 100.0, 4.0
    C[C_J:C_J + 9] = C[C_JINV:C_JINV + 9] = np.eye(3).ravel()
    C[C_TUBE], C[C_TILT], C[C_GMARGIN] = 10.0, 1.2, 0.2
    C[C_MIX:C_MIX + 16] = np.eye(4).ravel()
    C[C_MIX + 16:C_MIX + 24] = (-100.0, 100.0) * 4
    g, s, _ = arena_layout(nc)
    G = A[g:s].reshape(5, G_COLS)
    G[:, G_N] = 2.0
    G[:, G_K:G_K + 2] = 1.0
    A[s + Z1] = 9.8
    A[A_YAW] = 2.0
    arena_load_path(A, data, unit_speed, closed, lo, hi)
    return A


def kernels() -> Kernels:
    """The kernels: compiled (once per process, cached on disk) where :func:`jit_enabled`,
    else the Python ones. Also installs the matching projection (``path_kernels.install``)."""
    path_kernels.install()
    jit = jit_enabled()
    if jit in _CACHE:
        return _CACHE[jit]
    if not jit:
        _CACHE[jit] = Kernels(tfl_step, pk.newton, None)
        return _CACHE[jit]
    callable_from_kernels(out._mul, out._add, out._rsqrt, out._cross, out._to_body, out._drag_jet,
                          out._atan2_jet2, out._d_row, out.outputs, pk.yaw_profile, nested, model_accel, _clamp, _mat3,
                          _chain, _rotor_thrusts, _feasible, _max_alpha, measure, solve4, laws, quat_to_dcm,
                          arena_layout, tfl_step)
    A = warm_arena(path_kernels._WARM_CURVE.kernel_arrays, True, False, -1.0, 1.0)
    args = ((1.0, 2.0, -2.0), (1.0, 0.0, 0.0), (1.0, 0.0, 0.0, 0.0), (0.0, 0.0, 0.0), 1, 1.0, True, 0.002)
    k_step = compiled(arena_step, A, 0.5, 1.0, 0.0, False, True, *args, one_signature=True)
    k_step(warm_arena(path_kernels._WARM_POLY.kernel_arrays, False, False, -2.0, 2.0), 0.5, 1.0, 0.0, False,
           False, *args)  # a curve of another kind, the controller's projection: no new compile
    _CACHE[jit] = Kernels(tfl_step, pk.Installed.newton, k_step)
    return _CACHE[jit]
