"""Flatness map of the quadrotor with the thrust's second-order dynamic extension, in frame P.

Frame P is NWU/FLU with ZYX Euler angles (see ``frames.py``). Plain floats: this runs every
control tick.

Model (the paper's eqs. 1–6, re-derived, with yaw kept in the translational dynamics):

    m p̈ = u Rz(ψ) d(θ, φ) − m g e₃,        d = Ry(θ) Rx(φ) e₃ = (sθ cφ, −sφ, cθ cφ)
    φ̈ = τφ,  θ̈ = τθ,  ψ̈ = τψ             (Euler angular accelerations as inputs)

d is the body up-axis in the yaw-aligned frame. The paper uses the other tilt order,
d_paper = (−sθ, cθ sφ, cθ cφ); the derivation below holds for any d(θ, φ) and reduces to the
paper's eqs. 29–33 with d_paper (a test checks exactly that).

Let f = (u/m) d (specific thrust in the yaw frame), so p̈ + g e₃ = Rz(ψ) f. Differentiating
twice, with Ṙz = ψ̇ Rz S (S = [e₃]×, S(a) = (−a_y, a_x, 0)):

    p⁽⁴⁾ = Rz(ψ) [ f̈ + 2 ψ̇ S ḟ + ψ̇² S² f + ψ̈ S f ]
    ḟ = (1/m) [ u̇ d + u (d_θ θ̇ + d_φ φ̇) ]
    f̈ = (1/m) [ ü d + u d_θ θ̈ + u d_φ φ̈ ]                                   ← N_p · (ü, τθ, τφ)
        + (1/m) [ 2 u̇ (d_θ θ̇ + d_φ φ̇) + u (d_θθ θ̇² + 2 d_θφ θ̇ φ̇ + d_φφ φ̇²) ] ← B_p

so, the yaw-aware form of the paper's eq. 34,

    [x⁽⁴⁾, y⁽⁴⁾, z⁽⁴⁾]ᵀ = N · [ü, τθ, τφ]ᵀ + B,      ψ̈ = τψ,
    N = Rz(ψ) N_p = (1/m) Rz(ψ) [ d | u d_θ | u d_φ ],
    B = Rz(ψ) [ B_p + 2 ψ̇ S ḟ + ψ̇² S² f + τψ S f ].

B is affine in τψ, which the yaw loop computes first. With ψ = ψ̇ = τψ = 0 this is the
paper's N, B. d, d_θ, d_φ are orthogonal with |d| = |d_φ| = 1, |d_θ| = cφ, so the inverse of
eq. 35 is explicit:

    q = Rz(−ψ) Υ − B_yaw,   ü = m d·q,   τθ = m d_θ·q / (u cφ²),   τφ = m d_φ·q / u.

Singular at u = 0 and cφ = 0 (|φ| = π/2); ``invert`` takes a floor for both (the guards)
and reports whether a floor was used.
"""

from __future__ import annotations

import math

from firmware_sim.rotations import Mat3, Vec3


def tilt_axis(theta: float, phi: float) -> tuple[Vec3, Vec3, Vec3, Vec3, Vec3, Vec3]:
    """d, d_θ, d_φ, d_θθ, d_θφ, d_φφ for d = (sθ cφ, −sφ, cθ cφ)."""
    st, ct = math.sin(theta), math.cos(theta)
    sp, cp = math.sin(phi), math.cos(phi)
    d = (st * cp, -sp, ct * cp)
    return (
        d,
        (ct * cp, 0.0, -st * cp),
        (-st * sp, -cp, -ct * sp),
        (-st * cp, 0.0, -ct * cp),
        (-ct * sp, 0.0, st * sp),
        (-st * cp, sp, -ct * cp),
    )


def b_yaw_frame(
    mass: float, u: float, du: float, theta: float, phi: float,
    dtheta: float, dphi: float, dpsi: float, tau_psi: float,
) -> tuple[Vec3, Vec3, Vec3, Vec3]:
    """B_yaw = B_p + 2ψ̇ S ḟ + ψ̇² S² f + τψ S f in the yaw frame, and d, d_θ, d_φ."""
    d, dt, dp, dtt, dtp, dpp = tilt_axis(theta, phi)
    im = 1.0 / mass
    r0 = dt[0] * dtheta + dp[0] * dphi
    r1 = dt[1] * dtheta + dp[1] * dphi
    r2 = dt[2] * dtheta + dp[2] * dphi
    t2, tp, p2 = dtheta * dtheta, 2.0 * dtheta * dphi, dphi * dphi
    b0 = im * (2.0 * du * r0 + u * (dtt[0] * t2 + dtp[0] * tp + dpp[0] * p2))
    b1 = im * (2.0 * du * r1 + u * (dtt[1] * t2 + dtp[1] * tp + dpp[1] * p2))
    b2 = im * (2.0 * du * r2 + u * (dtt[2] * t2 + dtp[2] * tp + dpp[2] * p2))
    # ḟ and f (yaw frame), horizontal parts only: S and S² have no z row.
    fd0 = im * (du * d[0] + u * r0)
    fd1 = im * (du * d[1] + u * r1)
    f0, f1 = im * u * d[0], im * u * d[1]
    w2 = dpsi * dpsi
    b0 += -2.0 * dpsi * fd1 - w2 * f0 - tau_psi * f1
    b1 += 2.0 * dpsi * fd0 - w2 * f1 + tau_psi * f0
    return (b0, b1, b2), d, dt, dp


def n_and_b(
    mass: float, u: float, du: float, theta: float, phi: float, psi: float,
    dtheta: float, dphi: float, dpsi: float, tau_psi: float,
) -> tuple[Mat3, Vec3]:
    """N (rows) and B of the module docstring, in frame P (for tests and analysis)."""
    (b0, b1, b2), d, dt, dp = b_yaw_frame(mass, u, du, theta, phi, dtheta, dphi, dpsi, tau_psi)
    c, s = math.cos(psi), math.sin(psi)
    im = 1.0 / mass
    # N_p's rows: (1/m) [ d | u d_θ | u d_φ ] (written out: the compiled GPI step calls this)
    n0 = (im * d[0], im * (u * dt[0]), im * (u * dp[0]))
    n1 = (im * d[1], im * (u * dt[1]), im * (u * dp[1]))
    n2 = (im * d[2], im * (u * dt[2]), im * (u * dp[2]))
    n = (
        (c * n0[0] - s * n1[0], c * n0[1] - s * n1[1], c * n0[2] - s * n1[2]),
        (s * n0[0] + c * n1[0], s * n0[1] + c * n1[1], s * n0[2] + c * n1[2]),
        n2,
    )
    return n, (c * b0 - s * b1, s * b0 + c * b1, b2)


def invert(
    mass: float, u: float, du: float, theta: float, phi: float, psi: float,
    dtheta: float, dphi: float, dpsi: float, tau_psi: float,
    ups: Vec3, u_floor: float, cphi2_floor: float,
) -> tuple[float, float, float, bool]:
    """(ü, τθ, τφ) realising p⁽⁴⁾ = Υ (the paper's eq. 35); last item: a guard floor was used."""
    (b0, b1, b2), d, dt, dp = b_yaw_frame(mass, u, du, theta, phi, dtheta, dphi, dpsi, tau_psi)
    c, s = math.cos(psi), math.sin(psi)
    q0 = c * ups[0] + s * ups[1] - b0
    q1 = -s * ups[0] + c * ups[1] - b1
    q2 = ups[2] - b2
    guarded = False
    ug = u
    if ug < u_floor:
        ug, guarded = u_floor, True
    cp = math.cos(phi)
    cp2 = cp * cp
    if cp2 < cphi2_floor:
        cp2, guarded = cphi2_floor, True
    ddu = mass * (d[0] * q0 + d[1] * q1 + d[2] * q2)
    tau_theta = mass * (dt[0] * q0 + dt[1] * q1 + dt[2] * q2) / (ug * cp2)
    tau_phi = mass * (dp[0] * q0 + dp[1] * q1 + dp[2] * q2) / ug
    return ddu, tau_theta, tau_phi, guarded


def euler_rates(roll: float, pitch: float, p: float, q: float, r: float, cpitch_floor: float) -> tuple[float, float, float, bool]:
    """ZYX Euler-angle rates from body rates (valid in NED/FRD and in P/FLU alike)."""
    sr, cr = math.sin(roll), math.cos(roll)
    cp = math.cos(pitch)
    guarded = False
    if abs(cp) < cpitch_floor:
        cp, guarded = math.copysign(cpitch_floor, cp), True
    tp = math.sin(pitch) / cp
    a = sr * q + cr * r
    return p + tp * a, cr * q - sr * r, a / cp, guarded


def body_acc_from_euler(
    roll: float, pitch: float, droll: float, dpitch: float, dyaw: float,
    ddroll: float, ddpitch: float, ddyaw: float,
) -> Vec3:
    """ω̇ = W(φ, θ) η̈ + Ẇ η̇ for ZYX angles: the body angular acceleration that realises η̈."""
    sr, cr = math.sin(roll), math.cos(roll)
    sp, cp = math.sin(pitch), math.cos(pitch)
    return (
        ddroll - sp * ddyaw - cp * dpitch * dyaw,
        cr * ddpitch + sr * cp * ddyaw - sr * droll * dpitch + cr * cp * droll * dyaw - sr * sp * dpitch * dyaw,
        -sr * ddpitch + cr * cp * ddyaw - cr * droll * dpitch - sr * cp * droll * dyaw - cr * sp * dpitch * dyaw,
    )


def body_torque(j: tuple, wdot: tuple[float, float, float], w: tuple[float, float, float]) -> tuple[float, float, float]:
    """τ = J ω̇ + ω × J ω (body FRD), J the inertia tensor."""
    a0, a1, a2 = wdot
    p, q, r = w
    h0 = j[0][0] * p + j[0][1] * q + j[0][2] * r
    h1 = j[1][0] * p + j[1][1] * q + j[1][2] * r
    h2 = j[2][0] * p + j[2][1] * q + j[2][2] * r
    return (
        j[0][0] * a0 + j[0][1] * a1 + j[0][2] * a2 + q * h2 - r * h1,
        j[1][0] * a0 + j[1][1] * a1 + j[1][2] * a2 + r * h0 - p * h2,
        j[2][0] * a0 + j[2][1] * a1 + j[2][2] * a2 + p * h1 - q * h0,
    )
