"""Rotors: the TFL mixer, layouts and the yaw sign convention, motor lag, limits, thrust loss."""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim.bus import ActuatorCommand, RotorThrustLoss
from firmware_sim.profile import load_vehicle_profile
from firmware_sim.rotors import LayoutKind, LayoutSpec, RotorBank, RotorSpec, Spin, tfl_mixer_matrix, wrench_from_thrusts, wrench_matrix
from firmware_sim.simulator import Simulator


@pytest.mark.parametrize("thrusts", [(1.0, 2.0, 3.0, 4.0), (2.45, 2.45, 2.45, 2.45), (0.0, 5.0, 1.0, 0.5)])
def test_tfl_paper_plus_layout_is_the_papers_mixer(thrusts) -> None:
    # (u_c, u_φ, u_θ, u_ψ) = M T (eq. 3); physics gives (u_c, L u_φ, L u_θ, u_ψ).
    p = load_vehicle_profile("tfl-paper")
    u = np.array(tfl_mixer_matrix()) @ np.array(thrusts)
    f, (tx, ty, tz) = wrench_from_thrusts(p.rotors, thrusts)
    assert (f, tx, ty, tz) == pytest.approx((u[0], 0.3 * u[1], 0.3 * u[2], u[3]), abs=1e-12)


def test_ccw_rotor_pushes_body_to_positive_yaw_frd() -> None:
    r_ccw = RotorSpec(pos_frd_m=(0.2, 0.0, 0.0), spin=Spin.CCW, max_thrust_n=5.0, torque_per_thrust_m=0.05)
    r_cw = RotorSpec(pos_frd_m=(0.2, 0.0, 0.0), spin=Spin.CW, max_thrust_n=5.0, torque_per_thrust_m=0.05)
    assert r_ccw.yaw_torque_sign == 1 and r_cw.yaw_torque_sign == -1
    assert wrench_from_thrusts([r_ccw], [2.0])[1][2] == pytest.approx(0.1)
    assert wrench_from_thrusts([r_cw], [2.0])[1][2] == pytest.approx(-0.1)
    # a front rotor pitches the nose up (+y FRD); a right rotor rolls left (−x FRD)
    assert wrench_from_thrusts([r_ccw], [2.0])[1][1] == pytest.approx(0.4)
    right = RotorSpec(pos_frd_m=(0.0, 0.2, 0.0), spin=Spin.CW, max_thrust_n=5.0)
    assert wrench_from_thrusts([right], [2.0])[1][0] == pytest.approx(-0.4)


def test_iris_follows_px4_quad_x_motor_order() -> None:
    # PX4 quad X: 1 front-right ccw, 2 back-left ccw, 3 front-left cw, 4 back-right cw
    p = load_vehicle_profile("iris")
    quadrants = [(r.pos_frd_m[0] > 0, r.pos_frd_m[1] > 0, r.spin) for r in p.rotors]
    assert quadrants == [(True, True, Spin.CCW), (False, False, Spin.CCW),
                         (True, False, Spin.CW), (False, True, Spin.CW)]
    # equal thrusts: no net torque
    _, tau = wrench_from_thrusts(p.rotors, [p.hover_thrust_per_rotor_n] * 4)
    assert max(abs(t) for t in tau) < 1e-15


@pytest.mark.parametrize("kind", [LayoutKind.PLUS, LayoutKind.X])
def test_layouts_are_symmetric_and_fully_actuated(kind) -> None:
    rotors = LayoutSpec(kind=kind, arm_length_m=0.25, max_thrust_n=6.0, torque_per_thrust_m=0.02).rotors()
    assert all(math.hypot(r.pos_frd_m[0], r.pos_frd_m[1]) == pytest.approx(0.25) for r in rotors)
    assert [r.spin for r in rotors] == [Spin.CCW, Spin.CW, Spin.CCW, Spin.CW]
    assert np.linalg.matrix_rank(np.array(wrench_matrix(rotors))) == 4


def test_motor_lag_step_response_matches_time_constant() -> None:
    r = RotorSpec(pos_frd_m=(0.2, 0, 0), spin=Spin.CCW, max_thrust_n=10.0, time_constant_s=0.05,
                  time_constant_down_s=0.1)
    bank = RotorBank([r], dt_s=0.001)
    for _ in range(50):  # one time constant
        bank.step([8.0])
    assert bank.thrust_n[0] == pytest.approx(8.0 * (1.0 - math.exp(-1.0)), rel=1e-12)
    for _ in range(1000):
        bank.step([8.0])
    # spin-down uses its own, slower time constant
    for _ in range(100):
        bank.step([0.0])
    assert bank.thrust_n[0] == pytest.approx(8.0 * math.exp(-1.0), rel=1e-6)


def test_commands_are_clipped_to_rotor_limits_and_nan_idles() -> None:
    r = RotorSpec(pos_frd_m=(0.2, 0, 0), spin=Spin.CCW, max_thrust_n=5.0, min_thrust_n=0.5,
                  time_constant_s=0.001)
    bank = RotorBank([r, r, r], dt_s=0.001, initial_thrust_n=(1.0, 1.0, 1.0))
    for _ in range(100):
        bank.step([50.0, -3.0, float("nan")])
    assert bank.thrust_n == pytest.approx([5.0, 0.5, 0.5], abs=1e-9)


def test_thrust_loss_fault_rolls_the_vehicle_toward_the_weak_rotor() -> None:
    # Given the TFL vehicle hovering, when the right rotor (T2) loses half its thrust at 0.1 s,
    # the body rolls right (+x FRD rate) and starts to sink.
    p = load_vehicle_profile("tfl-paper")
    h = p.hover_thrust_per_rotor_n
    T = (h,) * 4
    sim = Simulator(p, initial_pos_ned_m=(0, 0, -5), initial_rotor_thrust_n=T,
                    faults=(RotorThrustLoss(rotor_index=1, fraction=0.5, start_us=100_000),))
    for k in range(300):
        if k == 100:
            assert sim.truth.rate_frd_rad_s == (0.0, 0.0, 0.0)
        sim.step_physics(k * 1000, ActuatorCommand(t_us=k * 1000, rotor_thrust_n=T))
    tr = sim.truth
    assert tr.rotor_thrust_n[1] == pytest.approx(0.5 * h)
    dt = 0.2
    # roll: τx = L (T4 − T2) = 0.3 · h/2 ; yaw: the cw rotor weaker → +z torque h/2 (coeff 1)
    assert tr.rate_frd_rad_s[0] == pytest.approx(0.3 * 0.5 * h * dt, rel=0.02)
    assert tr.rate_frd_rad_s[2] == pytest.approx(0.5 * h * dt, rel=0.02)
    assert tr.vel_ned_m_s[2] > 0.0


def test_rotor_spec_validation() -> None:
    with pytest.raises(ValueError, match="max_thrust_n"):
        RotorSpec(pos_frd_m=(0, 0, 0), spin=Spin.CW, max_thrust_n=0.0)
    with pytest.raises(ValueError, match="min_thrust_n"):
        RotorSpec(pos_frd_m=(0, 0, 0), spin=Spin.CW, max_thrust_n=1.0, min_thrust_n=2.0)
    with pytest.raises(ValueError, match="time_constant_s"):
        RotorSpec(pos_frd_m=(0, 0, 0), spin=Spin.CW, max_thrust_n=1.0, time_constant_s=0.0)


@pytest.mark.parametrize("name", ["tfl-paper", "iris"])
def test_compiled_rotor_step_matches_the_loop(name: str) -> None:
    p = load_vehicle_profile(name)
    a = RotorBank(p.rotors, dt_s=0.001)
    b = RotorBank(p.rotors, dt_s=0.001)
    a.set_thrust_loss(2, 0.3)
    b.set_thrust_loss(2, 0.3)
    rng = np.random.default_rng(0)
    for _ in range(300):
        cmd = tuple(rng.uniform(-1.0, 12.0, 4))
        assert a.step(cmd) == pytest.approx(b.step_fast(cmd), abs=1e-13)
        assert a.thrust_n == b.thrust_n
