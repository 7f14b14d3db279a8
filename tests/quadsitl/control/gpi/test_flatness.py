"""N and B of the yaw-aware flatness map (flatness.py) against the vehicle model itself.

Oracle: the translational model m p̈ = −u R_ned_frd e_z + m g e_z (built from the project's
quaternion helpers, in NED, then turned into frame P by frames.py) is differentiated twice
numerically along inputs whose highest derivatives are (ü, τθ, τφ, τψ); the result must be
N·(ü, τθ, τφ) + B at random states, ψ ≠ 0 included.
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim.rotations import quat_from_euler, quat_rotate
from quadsitl.control.gpi.flatness import body_acc_from_euler, euler_rates, invert, n_and_b
from quadsitl.control.gpi.frames import euler_p_to_ned, vec_ned_to_p

M, G = 1.5, 9.80665


def _acc_p(u, th, ph, psi):
    """p̈ in frame P from the NED/FRD model, via the quaternion of the P-frame Euler angles."""
    roll, pitch, yaw = euler_p_to_ned(ph, th, psi)
    q = quat_from_euler(roll, pitch, yaw)
    f = quat_rotate(q, (0.0, 0.0, -u / M))
    return np.array(vec_ned_to_p((f[0], f[1], f[2] + G)))


def _random_states(n, seed=3):
    rng = np.random.default_rng(seed)
    for _ in range(n):
        yield dict(
            u=rng.uniform(5.0, 25.0), du=rng.uniform(-5, 5), ddu=rng.uniform(-20, 20),
            th=rng.uniform(-0.8, 0.8), dth=rng.uniform(-2, 2), ddth=rng.uniform(-10, 10),
            ph=rng.uniform(-0.8, 0.8), dph=rng.uniform(-2, 2), ddph=rng.uniform(-10, 10),
            psi=rng.uniform(-3.1, 3.1), dpsi=rng.uniform(-2, 2), ddpsi=rng.uniform(-10, 10),
        )


@pytest.mark.parametrize("s", list(_random_states(25)))
def test_n_and_b_match_the_models_fourth_derivative(s):
    def a(t):
        return _acc_p(
            s["u"] + s["du"] * t + 0.5 * s["ddu"] * t * t,
            s["th"] + s["dth"] * t + 0.5 * s["ddth"] * t * t,
            s["ph"] + s["dph"] * t + 0.5 * s["ddph"] * t * t,
            s["psi"] + s["dpsi"] * t + 0.5 * s["ddpsi"] * t * t,
        )

    h = 1e-3
    snap_fd = (-a(2 * h) + 16 * a(h) - 30 * a(0) + 16 * a(-h) - a(-2 * h)) / (12 * h * h)
    n, b = n_and_b(M, s["u"], s["du"], s["th"], s["ph"], s["psi"], s["dth"], s["dph"], s["dpsi"], s["ddpsi"])
    snap = np.array(n) @ np.array([s["ddu"], s["ddth"], s["ddph"]]) + np.array(b)
    np.testing.assert_allclose(snap, snap_fd, rtol=1e-5, atol=1e-5 * (1 + np.abs(snap_fd).max()))


@pytest.mark.parametrize("s", list(_random_states(10, seed=5)))
def test_invert_is_the_inverse_of_n_and_b(s):
    n, b = n_and_b(M, s["u"], s["du"], s["th"], s["ph"], s["psi"], s["dth"], s["dph"], s["dpsi"], s["ddpsi"])
    ups = tuple(np.array(n) @ np.array([s["ddu"], s["ddth"], s["ddph"]]) + np.array(b))
    ddu, tth, tph, guarded = invert(M, s["u"], s["du"], s["th"], s["ph"], s["psi"], s["dth"], s["dph"], s["dpsi"],
                                     s["ddpsi"], ups, 1e-3, 1e-6)
    assert not guarded
    assert (ddu, tth, tph) == pytest.approx((s["ddu"], s["ddth"], s["ddph"]), rel=1e-9, abs=1e-9)


def test_zero_yaw_reduces_to_the_unrotated_map():
    s = next(_random_states(1, seed=9))
    n0, _ = n_and_b(M, s["u"], s["du"], s["th"], s["ph"], 0.0, s["dth"], s["dph"], 0.0, 0.0)
    # ψ = ψ̇ = τψ = 0: N = (1/m)[d | u d_θ | u d_φ] (the paper's eq. 32 structure)
    st, ct, sp, cp = math.sin(s["th"]), math.cos(s["th"]), math.sin(s["ph"]), math.cos(s["ph"])
    expect = np.array([[st * cp, s["u"] * ct * cp, -s["u"] * st * sp],
                       [-sp, 0.0, -s["u"] * cp],
                       [ct * cp, -s["u"] * st * cp, -s["u"] * ct * sp]]) / M
    np.testing.assert_allclose(np.array(n0), expect, rtol=1e-12)


def test_guard_floors_at_zero_thrust_and_ninety_degrees_roll():
    *_, guarded = invert(M, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, (1.0, 0.0, 0.0), 1.0, 0.05)
    assert guarded
    out = invert(M, 10.0, 0.0, 0.0, math.pi / 2, 0.0, 0.0, 0.0, 0.0, 0.0, (1.0, 1.0, 0.0), 1.0, 0.05)
    assert out[3] and all(math.isfinite(v) for v in out[:3])


def _w_matrix(roll, pitch):
    sr, cr, sp, cp = math.sin(roll), math.cos(roll), math.sin(pitch), math.cos(pitch)
    return np.array([[1.0, 0.0, -sp], [0.0, cr, sr * cp], [0.0, -sr, cr * cp]])


@pytest.mark.parametrize("seed", range(5))
def test_euler_kinematics_round_trip_and_acceleration(seed):
    rng = np.random.default_rng(seed)
    eta, deta, ddeta = rng.uniform(-0.9, 0.9, 3), rng.uniform(-2, 2, 3), rng.uniform(-5, 5, 3)
    w = _w_matrix(eta[0], eta[1]) @ deta
    *rates, guarded = euler_rates(eta[0], eta[1], *w, 1e-3)
    assert not guarded
    np.testing.assert_allclose(rates, deta, rtol=1e-12, atol=1e-12)

    def omega(t):
        e = eta + deta * t + 0.5 * ddeta * t * t
        return _w_matrix(e[0], e[1]) @ (deta + ddeta * t)

    h = 1e-5
    fd = (omega(h) - omega(-h)) / (2 * h)
    got = body_acc_from_euler(eta[0], eta[1], *deta, *ddeta)
    np.testing.assert_allclose(got, fd, rtol=1e-7, atol=1e-7)
