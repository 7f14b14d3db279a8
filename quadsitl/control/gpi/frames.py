"""NED/FRD ↔ the GPI paper's frame: the one place the z-axis flips.

The paper (Fernández-Caballero et al. 2015, eqs. 1–6) writes the translational dynamics with
z up: m z̈ = u·(…) − m g. Inside ``quadsitl.control.gpi`` we use

- world frame **P = NWU** (x north, y west, z up) and body frame **FLU** (forward, left, up),
- ZYX Euler angles (roll φ, pitch θ, yaw ψ) of ``R_P_FLU``; thrust u along body +z (up).

Both are the NED/FRD frames turned by π about north: with ``C = diag(1, −1, −1)``,
``v_P = C v_NED``, ``v_FLU = C v_FRD`` and ``R_P_FLU = C R_NED_FRD C``. Because
``C Rz(ψ) C = Rz(−ψ)``, ``C Ry(θ) C = Ry(−θ)`` and ``C Rx(φ) C = Rx(φ)``, the Euler angles map
as ``φ_P = φ_NED``, ``θ_P = −θ_NED``, ``ψ_P = −ψ_NED`` (and so do their rates and accelerations).

Everything else in the package is either in P (flatness, compensators) or in FRD (the
rotational realisation, which talks to the allocation); nothing else flips a sign.
"""

from __future__ import annotations

from firmware_sim.rotations import Vec3


def vec_ned_to_p(v: Vec3) -> Vec3:
    return (v[0], -v[1], -v[2])


def vec_p_to_ned(v: Vec3) -> Vec3:
    return (v[0], -v[1], -v[2])


def euler_ned_to_p(roll: float, pitch: float, yaw: float) -> Vec3:
    """ZYX Euler angles (or their rates/accelerations) of R_NED_FRD → those of R_P_FLU."""
    return (roll, -pitch, -yaw)


def euler_p_to_ned(roll: float, pitch: float, yaw: float) -> Vec3:
    return (roll, -pitch, -yaw)


def yaw_ned_to_p(yaw_ned: float) -> float:
    return -yaw_ned
