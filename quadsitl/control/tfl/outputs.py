"""TFL virtual outputs, their Lie derivatives and the decoupling matrix, in NED/FRD.

Model (re-derived in our frames rather than copied: the paper's R₁, R₂ of eq. 1 as extracted
describe a *mirrored* horizontal frame — paper (Ẍ, Ÿ) = −(Ÿ, Ẍ) of a right-handed ZYX
vehicle, a reflection): world NED, body FRD, thrust T along body −z,

    p̈ = g e_d − (T/m) b₃,   b₃ = R e₃ (body down axis in NED),   Ṙ = R [ω]×,
    J ω̇ = τ − ω × Jω.

Dynamic extension (eq. 7): T = ζ₁, ζ̇₁ = ζ₂, ζ̇₂ = u₁; inputs u = (u₁, τ_x, τ_y, τ_z). Torques
replace the paper's (u_φ, u_θ, u_ψ) = τ/L scaling, so det D below lacks eq. 13's L².

Virtual outputs (eq. 10), using the projection λ = ϖ(p) (eq. 9) of ``mission.paths``:

- transverse α = (s₁, s₂): the offset e = p − σ(λ) in the frame built from the tangent and
  the vertical (``mission.paths.frame``): s₁ = e·n₁ = (e_y σ′_x − e_x σ′_y)/|σ′_h| (right of
  the path), s₂ = e·n₂ = e_z |σ′|/|σ′_h| (below it) — the closed forms use e·σ′ = 0;
- tangential π₁ = S(ϖ(p)), the arc length (so η₁₂ is the true speed along the path; the
  paper's graph curve has λ = x, which is up to 2.6 % off);
- yaw in constraint form π₂ = ψ − f(S) (Assumption 2: ∂π₂/∂ψ = 1), ψ the ZYX Euler yaw.

Lie derivatives — the verifiable way, no path-specific algebra: the position derivatives
p, ṗ, p̈, p⃛ and the drift part of p⁽⁴⁾ come from the extended state; they form a truncated
Taylor series ("jet") of p(t) to order 4, which is pushed through ϖ (solving the implicit
projection Φ = (σ(λ) − p)·σ′(λ) = 0 order by order: each order is linear in the new
coefficient with slope G_λ), through σ, σ′, the frame and the arc length. Jet coefficient k
times k! is L_fᵏ of the output; the order-4 coefficient, computed with the drift part of
p⁽⁴⁾, gives L_f⁴. Every output's input coefficient at order 4 is ∇F(p)·L_g L_f³ p, so

    D = [∇s₁; ∇s₂; ∇S]·L_g L_f³ p   (rows 1–3, eq. 12),   row 4 = L_g L_f π₂ = ∂ψ̈/∂τ,

with analytic gradients ∇F. Tests check all of it against finite differences.
det D = −(c_φ/c_θ) T² det[∇s₁; ∇s₂; ∇S] / (m³ I_x I_y I_z) for diagonal J (cf. eq. 13).

Plain floats throughout: this runs every control tick. ``outputs`` is the kernel: plain
Python on floats and tuples, written so that numba compiles it unchanged (``tfl.kernels``);
``evaluate`` is its entry from a curve object and a ``YawCommand``.
"""

from __future__ import annotations

import math

from mission.paths.kernel import yaw_profile
from mission.paths.path_reference import YawMode


def _mul(a, b):
    """Truncated product of two jets (5 coefficients each; the first k of the product need
    only the first k of each)."""
    a0, a1, a2, a3, a4 = a[0], a[1], a[2], a[3], a[4]
    b0, b1, b2, b3, b4 = b[0], b[1], b[2], b[3], b[4]
    return (a0 * b0, a0 * b1 + a1 * b0, a0 * b2 + a1 * b1 + a2 * b0,
            a0 * b3 + a1 * b2 + a2 * b1 + a3 * b0, a0 * b4 + a1 * b3 + a2 * b2 + a3 * b1 + a4 * b0)


def _add(a, b):
    return (a[0] + b[0], a[1] + b[1], a[2] + b[2], a[3] + b[3], a[4] + b[4])


def _rsqrt(a):
    """Jet of a^(-1/2) (a[0] > 0)."""
    # y = a^(-1/2):  a y' = -½ a' y  → coefficient recurrence
    y = [a[0] ** -0.5, 0.0, 0.0, 0.0, 0.0]
    for k in range(1, 5):
        acc = 0.0
        for j in range(1, k + 1):
            acc += (-0.5 * j - (k - j)) * a[j] * y[k - j]  # from k a₀ y_k = Σ (−½ j − (k−j)) a_j y_{k−j}
        y[k] = acc / (k * a[0])
    return (y[0], y[1], y[2], y[3], y[4])


def _cross(a, b):
    return (a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0])


def _to_body(R, x):
    """Rᵀx (R = R_ned_frd rows)."""
    return (R[0][0] * x[0] + R[1][0] * x[1] + R[2][0] * x[2], R[0][1] * x[0] + R[1][1] * x[1] + R[2][1] * x[2],
            R[0][2] * x[0] + R[1][2] * x[1] + R[2][2] * x[2])


def _drag_jet(c, R, w, wd, K):
    """Add the body linear drag to the position jet ``c`` (flat: axis i's coefficient k at
    5i + k) in place; return B_b (body 3×3).

    f = R K Rᵀ v is the drag acceleration (p̈ gets −f); with body coordinates x_b = Rᵀx and
    ẋ_b = Rᵀẋ − ω × x_b: ḟ = R(ω × h + K v̇_b), h = K v_b, and f̈ = R(ω × f_b1 + ω̇ × h +
    ω × ḣ + K v̈_b). ω̇ (an input through τ) enters f̈ as R B_b ω̇ with B_b = K[v_b]× − [h]×:
    the drift ω̇ goes into the jet, B_b into D.
    """
    kx, ky, kz = K[0], K[1], K[2]
    vb = _to_body(R, (c[1], c[6], c[11]))
    h = (kx * vb[0], ky * vb[1], kz * vb[2])
    for i in range(3):  # R y = Σ_k R[i][k] y_k, row by row
        c[5 * i + 2] -= 0.5 * (R[i][0] * h[0] + R[i][1] * h[1] + R[i][2] * h[2])
    ab = _to_body(R, (2.0 * c[2], 2.0 * c[7], 2.0 * c[12]))
    wv = _cross(w, vb)
    vbd = (ab[0] - wv[0], ab[1] - wv[1], ab[2] - wv[2])
    hd = (kx * vbd[0], ky * vbd[1], kz * vbd[2])
    wh = _cross(w, h)
    fb1 = (wh[0] + hd[0], wh[1] + hd[1], wh[2] + hd[2])
    for i in range(3):
        c[5 * i + 3] -= (R[i][0] * fb1[0] + R[i][1] * fb1[1] + R[i][2] * fb1[2]) / 6.0
    jb = _to_body(R, (6.0 * c[3], 6.0 * c[8], 6.0 * c[13]))
    wa, wdv, wvd = _cross(w, ab), _cross(wd, vb), _cross(w, vbd)
    vbdd = (jb[0] - wa[0] - wdv[0] - wvd[0], jb[1] - wa[1] - wdv[1] - wvd[1], jb[2] - wa[2] - wdv[2] - wvd[2])
    a, b, e = _cross(w, fb1), _cross(wd, h), _cross(w, hd)
    fb2 = (a[0] + b[0] + e[0] + kx * vbdd[0], a[1] + b[1] + e[1] + ky * vbdd[1],
           a[2] + b[2] + e[2] + kz * vbdd[2])
    for i in range(3):
        c[5 * i + 4] -= (R[i][0] * fb2[0] + R[i][1] * fb2[1] + R[i][2] * fb2[2]) / 24.0
    # B_b = K[v_b]× − [h]×, [x]× the cross-product matrix
    return ((0.0, -kx * vb[2] + h[2], kx * vb[1] - h[1]),
            (ky * vb[2] - h[2], 0.0, -ky * vb[0] + h[0]),
            (-kz * vb[1] + h[1], kz * vb[0] - h[0], 0.0))


def _atan2_jet2(x0, x1, x2, y0, y1, y2):
    """Heading atan2(y, x) and its 1st, 2nd time derivatives from jets (coefficients)."""
    xd, yd, xdd, ydd = x1, y1, 2.0 * x2, 2.0 * y2
    d = x0 * x0 + y0 * y0
    rate = (x0 * yd - y0 * xd) / d
    ddot = 2.0 * (x0 * xd + y0 * yd)
    acc = (x0 * ydd - y0 * xdd) / d - rate * ddot / d
    return math.atan2(y0, x0), rate, acc


def _d_row(gF, b3, r1, r2, tm, m, Jinv, has_drag, drag_in):
    """Row of D for an output with gradient ∇F (eq. 12)."""
    gb = gF[0] * b3[0] + gF[1] * b3[1] + gF[2] * b3[2]
    g1 = gF[0] * r1[0] + gF[1] * r1[1] + gF[2] * r1[2]
    g2 = gF[0] * r2[0] + gF[1] * r2[1] + gF[2] * r2[2]
    # ∂F⁽⁴⁾/∂ω̇ as a body row: thrust tilting (T/m)(−g₂, g₁, 0), plus drag (∇F)_bᵀ B_b
    w0, w1, w2 = -tm * g2, tm * g1, 0.0
    if has_drag:
        w0 += g1 * drag_in[0][0] + g2 * drag_in[1][0] + gb * drag_in[2][0]
        w1 += g1 * drag_in[0][1] + g2 * drag_in[1][1] + gb * drag_in[2][1]
        w2 += g1 * drag_in[0][2] + g2 * drag_in[1][2] + gb * drag_in[2][2]
    return (-gb / m, -(w0 * Jinv[0][0] + w1 * Jinv[1][0] + w2 * Jinv[2][0]),
            -(w0 * Jinv[0][1] + w1 * Jinv[1][1] + w2 * Jinv[2][1]),
            -(w0 * Jinv[0][2] + w1 * Jinv[1][2] + w2 * Jinv[2][2]))


YAW_TANGENT = 2  # ``yaw_mode`` codes of ``outputs``: those of ``mission.paths.kernel.yaw_profile``
_YAW_CODES = {YawMode.FIXED: 0, YawMode.SINE: 1, YawMode.TANGENT: YAW_TANGENT}


def yaw_code(yaw_cmd):
    """(mode code, (yaw, amplitude, wavenumber, phase)) of a ``YawCommand``: the kernel's form."""
    return _YAW_CODES[yaw_cmd.mode], (float(yaw_cmd.yaw_rad), float(yaw_cmd.amplitude_rad),
                                      float(yaw_cmd.wavenumber_rad_m), float(yaw_cmd.phase_rad))


def evaluate(path, lam0, g_lam, s0, p, v, R, w, T, Tdot, m, grav, J, Jinv, yaw_cmd, drag=None, dist=None):
    """All TFL quantities at one state (plain floats): :func:`outputs` for a curve object and a
    ``mission.paths.path_reference.YawCommand``; ``drag``, ``dist`` None for none."""
    mode, par = yaw_code(yaw_cmd)
    return outputs(path.derivs(lam0, 5), path.unit_speed, lam0, g_lam, s0, p, v, R, w, T, Tdot, m, grav,
                   J, Jinv, mode, par, drag is not None, drag or (0.0, 0.0, 0.0), dist is not None,
                   dist or (0.0, 0.0, 0.0))


def outputs(d, unit_speed, lam0, g_lam, s0, p, v, R, w, T, Tdot, m, grav, J, Jinv, yaw_mode, yaw_par,
            has_drag, drag, has_dist, dist):
    """All TFL quantities at one state (plain floats).

    Parameters: ``d`` = (σ, σ′, …, σ⁽⁵⁾) at ``lam0`` = ϖ(p) (``curve.derivs(lam0, 5)``),
    ``unit_speed`` whether the curve's parameter is arc length, ``g_lam`` G_λ at lam0; ``s0`` =
    S(lam0); p, v NED; R = R_ned_frd rows; w body rate FRD; T, Tdot = ζ₁, ζ₂; m, grav; J, Jinv
    as 3×3 row tuples; ``yaw_mode``, ``yaw_par`` the yaw command (``yaw_code``); ``drag`` (if
    ``has_drag``) the body linear drag per kilogram K = (c_x, c_y, c_z)/m, 1/s (see the module
    docstring); ``dist`` (if ``has_dist``) a constant NED acceleration (m/s²) the model adds to
    p̈ (the estimated disturbance: it shifts p̈ only, its time derivatives are taken as zero).

    Returns ``(xi1, xi2, eta1, eta2, lf4, D, extras)``: xi1, xi2, eta1 4-tuples
    (value, 1st, 2nd, 3rd time derivative), eta2 = (π₂, π̇₂), lf4 = (L_f⁴s₁, L_f⁴s₂, L_f⁴S,
    L_f²π₂), D the 4×4 decoupling matrix (tuple of rows), extras = (ψ, f, ḟ, speed ṡ, ∇F).
    """
    # ---- position jet of p(t) from the extended state (drift part at order 4)
    r1 = (R[0][0], R[1][0], R[2][0])
    r2 = (R[0][1], R[1][1], R[2][1])
    b3 = (R[0][2], R[1][2], R[2][2])
    wx, wy, wz = w[0], w[1], w[2]
    Jw = (J[0][0] * wx + J[0][1] * wy + J[0][2] * wz, J[1][0] * wx + J[1][1] * wy + J[1][2] * wz,
          J[2][0] * wx + J[2][1] * wy + J[2][2] * wz)
    cx, cy, cz = wy * Jw[2] - wz * Jw[1], wz * Jw[0] - wx * Jw[2], wx * Jw[1] - wy * Jw[0]
    wdx = -(Jinv[0][0] * cx + Jinv[0][1] * cy + Jinv[0][2] * cz)  # drift ω̇
    wdy = -(Jinv[1][0] * cx + Jinv[1][1] * cy + Jinv[1][2] * cz)
    wdz = -(Jinv[2][0] * cx + Jinv[2][1] * cy + Jinv[2][2] * cz)
    tm, tdm = T / m, Tdot / m
    a1, a2, a3 = wx * wz, wy * wz, -(wx * wx + wy * wy)  # ω×(ω×e₃) in body
    c = [0.0] * 15  # the jets of p, flat: axis i's coefficient k at 5i + k
    for i in range(3):
        db3 = wy * r1[i] - wx * r2[i]
        ddb3 = a1 * r1[i] + a2 * r2[i] + a3 * b3[i] + wdy * r1[i] - wdx * r2[i]
        acc = -tm * b3[i] + (grav if i == 2 else 0.0)
        jerk = -tdm * b3[i] - tm * db3
        snap = -2.0 * tdm * db3 - tm * ddb3
        o = 5 * i
        c[o], c[o + 1], c[o + 2], c[o + 3], c[o + 4] = p[i], v[i], 0.5 * acc, jerk / 6.0, snap / 24.0
    if has_dist:
        for i in range(3):
            c[5 * i + 2] += 0.5 * dist[i]
    drag_in = ((0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0))
    if has_drag:
        drag_in = _drag_jet(c, R, w, (wdx, wdy, wdz), drag)

    # ---- projection jet λ(t): solve Φ(t) = (σ(λ(t)) − p(t))·σ′(λ(t)) = 0 order by order
    d0, d1, d2, d3, d4, d5 = d[0], d[1], d[2], d[3], d[4], d[5]
    # e = p − σ(λ(t)) and g = σ′(λ(t)) jets; σ(λ₀ + δ) = Σ σ⁽ᵏ⁾ δᵏ/k!, with the coefficients of
    # δᵏ (k ≥ 2) at order n needing only λ₁ … λ_{n−1}
    e = c  # (flat as c; c is not needed any more)
    g = [0.0] * 15
    for i in range(3):
        e[5 * i] = c[5 * i] - d0[i]
        g[5 * i] = d1[i]
    lam = [lam0, 0.0, 0.0, 0.0, 0.0]
    inv_g = 1.0 / g_lam
    for n in range(1, 5):
        l1, l2, l3 = lam[1], lam[2], lam[3]
        if n == 2:
            p2, p3, p4 = l1 * l1, 0.0, 0.0
        elif n == 3:
            p2, p3, p4 = 2.0 * l1 * l2, l1 * l1 * l1, 0.0
        elif n == 4:
            p2, p3, p4 = l2 * l2 + 2.0 * l1 * l3, 3.0 * l1 * l1 * l2, l1 * l1 * l1 * l1
        else:
            p2 = p3 = p4 = 0.0
        phi = 0.0
        for i in range(3):
            o = 5 * i
            e[o + n] -= 0.5 * d2[i] * p2 + d3[i] * p3 / 6.0 + d4[i] * p4 / 24.0
            g[o + n] = 0.5 * d3[i] * p2 + d4[i] * p3 / 6.0 + d5[i] * p4 / 24.0
            for j in range(n + 1):
                phi -= e[o + j] * g[o + n - j]
        ln = -phi * inv_g  # Φₙ is linear in λₙ with slope G_λ
        lam[n] = ln
        for i in range(3):
            e[5 * i + n] -= d1[i] * ln
            g[5 * i + n] += d2[i] * ln
    ex, ey, ez = (e[0], e[1], e[2], e[3], e[4]), (e[5], e[6], e[7], e[8], e[9]), (e[10], e[11], e[12], e[13], e[14])
    gx, gy, gz = (g[0], g[1], g[2], g[3], g[4]), (g[5], g[6], g[7], g[8], g[9]), (g[10], g[11], g[12], g[13], g[14])

    # ---- transverse outputs s₁, s₂ and arc length S
    h2 = _add(_mul(gx, gx), _mul(gy, gy))
    inv_h = _rsqrt(h2)
    m1, m2 = _mul(ey, gx), _mul(ex, gy)
    s1 = _mul((m1[0] - m2[0], m1[1] - m2[1], m1[2] - m2[2], m1[3] - m2[3], m1[4] - m2[4]), inv_h)
    if unit_speed:
        speed = (1.0, 0.0, 0.0, 0.0, 0.0)
        S = (s0, lam[1], lam[2], lam[3], lam[4])
    else:
        sp2 = _add(h2, _mul(gz, gz))
        speed = _mul(sp2, _rsqrt(sp2))  # |σ′(λ(t))|
        q = _mul(speed, (lam[1], 2.0 * lam[2], 3.0 * lam[3], 4.0 * lam[4], 0.0))  # 4 coefficients used
        S = (s0, q[0], 0.5 * q[1], q[2] / 3.0, 0.25 * q[3])
    s2 = _mul(ez, _mul(speed, inv_h))

    # ---- gradients ∇F(p) (λ held by the projection: ∇λ = σ′/G_λ)
    rho = speed[0]
    h0 = math.sqrt(h2[0])
    hp = (d1[0] * d2[0] + d1[1] * d2[1]) / h0
    rhop = (d1[0] * d2[0] + d1[1] * d2[1] + d1[2] * d2[2]) / rho
    gl = (d1[0] / g_lam, d1[1] / g_lam, d1[2] / g_lam)
    e0x, e0y, e0z = ex[0], ey[0], ez[0]
    k1 = (e0y * d2[0] - e0x * d2[1]) / h0 - s1[0] * hp / h0
    k2 = -d1[2] * rho / h0 + e0z * (rhop / h0 - rho * hp / (h0 * h0))
    grads = (
        (-d1[1] / h0 + k1 * gl[0], d1[0] / h0 + k1 * gl[1], k1 * gl[2]),
        (k2 * gl[0], k2 * gl[1], rho / h0 + k2 * gl[2]),
        (rho * gl[0], rho * gl[1], rho * gl[2]),
    )

    # ---- yaw: ψ = atan2(R10, R00) to 2nd order, and the reference f
    x0, y0 = R[0][0], R[1][0]
    xd = wz * R[0][1] - wy * R[0][2]
    yd = wz * R[1][1] - wy * R[1][2]
    q1, q2 = wx * wy + wdz, wx * wz - wdy  # r̈₁ (drift) = −(ω_y²+ω_z²) r₁ + q1 r₂ + q2 r₃
    q0 = -(wy * wy + wz * wz)
    xdd = q0 * R[0][0] + q1 * R[0][1] + q2 * R[0][2]
    ydd = q0 * R[1][0] + q1 * R[1][1] + q2 * R[1][2]
    psi, psid, psidd = _atan2_jet2(x0, xd, 0.5 * xdd, y0, yd, 0.5 * ydd)
    dd = x0 * x0 + y0 * y0
    cyaw_y = (y0 * R[0][2] - x0 * R[1][2]) / dd  # ∂ψ̈/∂ω̇_y
    cyaw_z = (x0 * R[1][1] - y0 * R[0][1]) / dd  # ∂ψ̈/∂ω̇_z  (= c_φ/c_θ)
    if yaw_mode == YAW_TANGENT:
        f, fd, fdd = _atan2_jet2(gx[0], gx[1], gx[2], gy[0], gy[1], gy[2])
        f += yaw_par[0]
    else:
        f0, f1, f2 = yaw_profile(yaw_mode, yaw_par[0], yaw_par[1], yaw_par[2], yaw_par[3], S[0])
        sd, sdd = S[1], 2.0 * S[2]
        f, fd, fdd = f0, f1 * sd, f2 * sd * sd + f1 * sdd
    pi2 = (psi - f + math.pi) % (2.0 * math.pi) - math.pi

    # ---- decoupling matrix D (eq. 12) and L_f⁴ (eq. 16)
    D = (_d_row(grads[0], b3, r1, r2, tm, m, Jinv, has_drag, drag_in),
         _d_row(grads[1], b3, r1, r2, tm, m, Jinv, has_drag, drag_in),
         _d_row(grads[2], b3, r1, r2, tm, m, Jinv, has_drag, drag_in),
         (0.0, cyaw_y * Jinv[1][0] + cyaw_z * Jinv[2][0],
          cyaw_y * Jinv[1][1] + cyaw_z * Jinv[2][1], cyaw_y * Jinv[1][2] + cyaw_z * Jinv[2][2]))
    xi1 = (s1[0], s1[1], 2.0 * s1[2], 6.0 * s1[3])
    xi2 = (s2[0], s2[1], 2.0 * s2[2], 6.0 * s2[3])
    eta1 = (S[0], S[1], 2.0 * S[2], 6.0 * S[3])
    lf4 = (24.0 * s1[4], 24.0 * s2[4], 24.0 * S[4], psidd - fdd)
    return xi1, xi2, eta1, (pi2, psid - fd), lf4, D, (psi, f, fd, S[1], grads)
