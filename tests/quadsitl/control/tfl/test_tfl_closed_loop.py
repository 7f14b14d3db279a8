"""TFL closed loop on an exact plant: in (ξ, η) coordinates it is linear with the designed poles.

Given the controller's model equal to the plant (no rotor lag, no limits), the controller
stepped at 1 kHz and the rigid body integrated with RK4, the transverse errors ξⱼ, the
along-path error and the yaw error must follow the linear chains the feedback (17) and the
auxiliary laws (18–20) design — the solution e^{At} x₀ of the companion system whose
characteristic polynomial has the profile's poles — up to the O(dt) of sampling.
"""

from __future__ import annotations

import math
from dataclasses import replace

import numpy as np
import pytest
from scipy.linalg import expm

from firmware_sim.rotations import quat_from_euler, quat_mul, quat_normalize, quat_to_dcm
from mission.paths import Circle, Line, MotionCommand, MotionMode, PathReference, PiecewiseProfile, YawCommand, YawMode, project
from quadsitl.control.model import RotorModel, VehicleModel
from quadsitl.control.tfl import make
from quadsitl.control.tfl.config import chain_gains, nested_feedback
from quadsitl.control.tfl.outputs import evaluate
from quadsitl.estimation.estimate import StateEstimate

M, G = 1.2, 9.81
J = np.array([[0.02, 0.0005, 0.0], [0.0005, 0.025, 0.0], [0.0, 0.0, 0.04]])
JINV = np.linalg.inv(J)
DT = 1e-3


def _model() -> VehicleModel:
    rotors = tuple(
        RotorModel(pos_frd_m=(0.2 * math.cos(a), 0.2 * math.sin(a), 0.0), yaw_torque_sign=s,
                   torque_per_thrust_m=0.05, min_thrust_n=-1e3, max_thrust_n=1e3, time_constant_s=0.0)
        for a, s in ((0.0, 1), (0.5 * math.pi, -1), (math.pi, 1), (1.5 * math.pi, -1)))
    return VehicleModel(mass_kg=M, inertia_kg_m2=tuple(map(tuple, J)), gravity_m_s2=G, rotors=rotors,
                        max_tilt_rad=1.0)


def _deriv(x: np.ndarray, T: float, tau: np.ndarray, dist=(0.0, 0.0, 0.0)) -> np.ndarray:
    v, q, w = x[3:6], x[6:10], x[10:13]
    R = np.array(quat_to_dcm(tuple(q)))
    dv = np.array([0.0, 0.0, G]) - (T / M) * R[:, 2] + np.array(dist)
    dq = 0.5 * np.array(quat_mul(tuple(q), (0.0, *w)))
    dw = JINV @ (tau - np.cross(w, J @ w))
    return np.concatenate([v, dv, dq, dw])


def _rk4(x, T, tau, dist=(0.0, 0.0, 0.0)):
    k1 = _deriv(x, T, tau, dist)
    k2 = _deriv(x + 0.5 * DT * k1, T, tau, dist)
    k3 = _deriv(x + 0.5 * DT * k2, T, tau, dist)
    k4 = _deriv(x + DT * k3, T, tau, dist)
    x = x + DT / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    x[6:10] = quat_normalize(tuple(x[6:10]))
    return x


def _est(t_us: int, x: np.ndarray) -> StateEstimate:
    q = tuple(float(c) for c in x[6:10])
    yaw = math.atan2(2 * (q[0] * q[3] + q[1] * q[2]), 1 - 2 * (q[2] ** 2 + q[3] ** 2))
    p = tuple(float(c) for c in x[0:3])
    return StateEstimate(t_us=t_us, pos_ned_m=p, vel_ned_m_s=tuple(float(c) for c in x[3:6]), q_ned_frd=q,
                         rate_frd_rad_s=tuple(float(c) for c in x[10:13]), yaw_rad=yaw, pos_meas_ned_m=p,
                         pos_meas_t_us=t_us, heading_meas_rad=yaw, attitude_valid=True, position_valid=True)


def _linear(poles, chain: list[float], n_steps: int) -> np.ndarray:
    """The chain's error e(t) from the companion system z⁽ⁿ⁾ = −Σ kᵢ z⁽ⁱ⁾ with the poles.

    ``chain`` = (e, ė, …) at t = 0; with one pole more than its length the system has an
    integral state ∫e, starting at 0.
    """
    integral = len(poles) == len(chain) + 1
    k = np.array(chain_gains(tuple(poles), len(chain)).k)
    n = len(k)
    A = np.zeros((n, n))
    A[:-1, 1:] = np.eye(n - 1)
    A[-1, :] = -k
    assert np.allclose(np.sort(np.linalg.eigvals(A).real), np.sort(poles))
    z = np.array(([0.0] if integral else []) + list(chain))
    step = expm(A * DT)
    out = []
    for _ in range(n_steps):
        out.append(z[1 if integral else 0])
        z = step @ z
    return np.array(out)


NO_NESTED_CLIPS = {"nested_speed_limit_m_s": 0.0, "nested_accel_limit_m_s2": 0.0, "nested_jerk_limit_m_s3": 0.0,
                   "nested_yaw_rate_limit_rad_s": 0.0}

CASES = {
    "line-point-sine": (Line(origin_ned_m=(0.0, 0.0, -2.0), direction_ned=(1.0, 0.5, -0.1)),
                        MotionCommand(mode=MotionMode.POINT, target_s_m=1.5),
                        YawCommand(mode=YawMode.SINE, amplitude_rad=0.5, wavenumber_rad_m=0.8)),
    "line-accel-fixed": (Line(origin_ned_m=(0.0, 0.0, -2.0), direction_ned=(0.3, 1.0, 0.0)),
                         MotionCommand(mode=MotionMode.ACCEL, accel=PiecewiseProfile(values=(0.3,))),
                         YawCommand(mode=YawMode.FIXED, yaw_rad=-0.4)),
    "circle-speed-tangent": (Circle(center_ned_m=(0.0, 0.0, -2.0), radius_m=3.0),
                             MotionCommand(mode=MotionMode.SPEED),  # v_ref = 0 (default profile)
                             YawCommand(mode=YawMode.TANGENT)),
}


def _entry(w: float, chain: list[float], n_steps: int) -> np.ndarray:
    """ξ*(t) of the entry reference (s + w)⁴ from (ξ, ξ̇, ξ̈, ξ⃛) at t = 0."""
    A = np.zeros((4, 4))
    A[:-1, 1:] = np.eye(3)
    A[-1, :] = [-w**4, -4 * w**3, -6 * w**2, -4 * w]  # (s + w)⁴ = s⁴ + 4w s³ + 6w² s² + 4w³ s + w⁴
    step = expm(A * DT)
    z = np.array(chain, dtype=float)
    out = []
    for _ in range(n_steps):
        out.append(z[0])
        z = step @ z
    return np.array(out)


@pytest.mark.parametrize("entry", [False, True])
@pytest.mark.parametrize("case", list(CASES))
def test_closed_loop_is_linear_with_the_designed_poles(case: str, entry: bool) -> None:
    path, motion, yaw = CASES[case]
    ref = PathReference(path=path, motion=motion, yaw=yaw)
    cfg = {"transverse_clip_m": 50.0, "rotor_lag_compensation": False, "motion_filter_rad_s": 0.0,
           "integral_accel_limit_m_s2": 1e3, "integral_yaw_acc_limit_rad_s2": 1e3,  # linear: no clamps
           "entry_filter_rad_s": 1.5 if entry else 0.0, "disturbance_observer_rad_s": 0.0,
           **NO_NESTED_CLIPS}
    ctrl = make(_model(), cfg, DT)
    poles = ctrl.cfg
    # Given: hovering 0.3 m right of and 0.2 m below the start of the path, nose 0.3 rad off
    lam0 = 0.5
    d = path.derivs(lam0, 1)
    t_hat = np.array(d[1]) / np.linalg.norm(d[1])
    n1 = np.array([-t_hat[1], t_hat[0], 0.0]) / math.hypot(t_hat[0], t_hat[1])
    p0 = np.array(d[0]) + 0.3 * n1 + np.array([0.0, 0.0, 0.2])
    x = np.concatenate([p0, [0.0, 0.0, 0.0], quat_from_euler(0.0, 0.0, 0.3), [0.0, 0.0, 0.0]])
    pr = project(path, tuple(p0))
    xi1, xi2, eta1, eta2, *_ = evaluate(path, pr.lam, pr.g_lam, path.arc_length(pr.lam), tuple(p0), (0, 0, 0),
                                        quat_to_dcm(tuple(x[6:10])), (0, 0, 0), M * G, 0.0, M, G,
                                        tuple(map(tuple, J)), tuple(map(tuple, JINV)), yaw)
    ctrl.engage(0, _est(0, x), M * G)
    n = 4000
    log = []
    for i in range(n):
        out = ctrl.step(i * 1000, _est(i * 1000, x), ref)
        assert out.status.value == "ok", out.reason
        sig = dict(out.signals)
        log.append((sig["xi_transverse_1_m"], sig["xi_transverse_2_m"], sig["eta11_lambda_m"],
                    sig["eta12_speed_m_s"], math.remainder(sig["eta21_yaw_rad"] - sig["eta21_ref_rad"], 2 * math.pi),
                    sig["eta13_accel_m_s2"]))
        x = _rk4(x, out.wrench.thrust_n, np.array(out.wrench.torque_frd_n_m))
    log = np.array(log)
    # Then: ξ₁, ξ₂ follow the 5th-order chain (∫ξ starts at 0) with the transverse poles; with
    # the entry reference (seeded at the offset, at rest: the vehicle hovers here) the error to
    # it starts (and so stays) at zero, and ξ is ξ*: (s + w)⁴
    for j, xi in enumerate((xi1, xi2)):
        if entry:
            pred = _entry(1.5, list(xi), n)
        else:
            pred = _linear(poles.transverse_poles, list(xi), n)
        assert np.max(np.abs(log[:, j] - pred)) < 5e-4
    # the along-path error its chain, the yaw error its chain
    if motion.mode is MotionMode.POINT:
        pred = _linear(poles.point_poles, [eta1[0] - motion.target_s_m, *eta1[1:]], n)
        assert np.max(np.abs(log[:, 2] - motion.target_s_m - pred)) < 3e-3
    elif motion.mode is MotionMode.SPEED:
        pred = _linear(poles.speed_poles, list(eta1[1:]), n)
        assert np.max(np.abs(log[:, 3] - pred)) < 3e-3
    else:
        a_ref = motion.accel.at(0.0)
        pred = _linear(poles.accel_poles, [eta1[2] - a_ref, eta1[3]], n)
        assert np.max(np.abs(log[:, 5] - a_ref - pred)) < 4e-3  # O(dt) grows with the poles: 3.3e-3
        speed_pred = eta1[1] + np.concatenate([[0.0], np.cumsum(a_ref + pred)[:-1]]) * DT
        assert np.max(np.abs(log[:, 3] - speed_pred)) < 5e-3 and log[-1, 3] > 0.8  # ṡ ramps at a_ref
    pred = _linear(poles.yaw_poles, list(eta2), n)
    assert np.max(np.abs(log[:, 4] - pred)) < 3e-3
    # and the motion is a real one (the test would pass trivially if nothing moved)
    assert np.ptp(log[:, 0]) > 0.2 and np.ptp(log[:, 4]) > 0.1


@pytest.mark.parametrize("observer", [False, True])
def test_disturbance_observer_estimates_a_steady_push_and_the_circle_is_flown_without_offset(observer: bool) -> None:
    # Given a circle flown at 2 m/s with a steady 1.5 m/s² push from the east (as a 4 m/s wind
    # on the iris), which the path frame sees turning at the lap frequency
    path = Circle(center_ned_m=(0.0, 0.0, -2.0), radius_m=3.0)
    ref = PathReference(path=path, motion=MotionCommand(mode=MotionMode.SPEED, speed=PiecewiseProfile(values=(2.0,))),
                        yaw=YawCommand(mode=YawMode.TANGENT))
    push = (0.0, -1.5, 0.0)
    ctrl = make(_model(), {"rotor_lag_compensation": False,
                           "disturbance_observer_rad_s": 5.0 if observer else 0.0}, DT)
    p0 = np.array(path.derivs(0.0, 0)[0])
    x = np.concatenate([p0, [0.0, 0.0, 0.0], quat_from_euler(0.0, 0.0, 0.0), [0.0, 0.0, 0.0]])
    ctrl.engage(0, _est(0, x), M * G)
    err = []
    for i in range(12000):
        out = ctrl.step(i * 1000, _est(i * 1000, x), ref)
        err.append(math.hypot(*(x[0:3] - np.array(path.derivs(project(path, tuple(x[0:3])).lam, 0)[0]))))
        x = _rk4(x, out.wrench.thrust_n, np.array(out.wrench.torque_frd_n_m), push)
    late = np.array(err[8000:])  # after 8 s (about a lap)
    if observer:
        # Then d̂ converges to the push, and the transverse error is its discretisation residue
        assert np.allclose(ctrl._dhat, push, atol=0.02)
        assert late.max() < 1e-5  # measured 2.2e-6 m
    else:
        # without it, ∫ξ chases the turning push
        assert late.max() > 0.1  # measured 0.25 m


def test_nested_form_is_the_linear_law_until_a_command_is_clipped_and_then_bounds_it() -> None:
    g = chain_gains((-4.0, -4.5, -5.0, -5.5, -2.5), 4, 2, 3.0)
    rng = np.random.default_rng(3)
    # ∫ξ, ξ, ξ̇, ξ̈, ξ⃛: the speed, acceleration and jerk commands clipped (orders 1, 2, 3)
    limits = (0.0, 0.0, 1.0, 3.0, 10.0)
    for _ in range(50):
        errs = tuple(float(e) for e in rng.normal(0.0, 1e-3, 5))
        linear = -sum(k * e for k, e in zip(g.k, errs))
        for lim in ((0.0,) * 5, limits):
            v, clipped = nested_feedback(g, errs, lim)
            assert v == pytest.approx(linear, rel=1e-12, abs=1e-12) and not clipped
    # a 2 m step in the offset (a GPS fix jumping): the linear law asks 1552 m/s⁴ per metre;
    # nested, the jerk command is clipped at 10 m/s³ and the snap asked is k₄ · 10
    v, clipped = nested_feedback(g, (0.0, 2.0, 0.0, 0.0, 0.0), limits)
    assert clipped and v == pytest.approx(-g.k[-1] * 10.0)
    assert -sum(k * e for k, e in zip(g.k, (0.0, 2.0, 0.0, 0.0, 0.0))) == pytest.approx(-2.0 * 1551.875)


def _trimmed_on_a_line(push: tuple[float, float, float]):
    """A point to hold on a line along north and the vehicle there, trimmed against a steady
    ``push`` from the east (tilted into it, the thrust balancing gravity and push): (ref, x,
    thrust)."""
    path = Line(origin_ned_m=(0.0, 0.0, -2.0), direction_ned=(1.0, 0.0, 0.0))
    ref = PathReference(path=path, motion=MotionCommand(mode=MotionMode.POINT, target_s_m=0.0),
                        yaw=YawCommand(mode=YawMode.FIXED, yaw_rad=0.0))
    roll = math.atan2(-push[1], G)  # b₃ = (0, −sin φ, cos φ) along (0, push, g)/|…|
    x = np.concatenate([[0.0, 0.0, -2.0], [0.0, 0.0, 0.0], quat_from_euler(roll, 0.0, 0.0), [0.0, 0.0, 0.0]])
    return ref, x, M * math.hypot(G, push[1])


@pytest.mark.parametrize("seed", [True, False])
def test_observer_seeded_at_the_trim_hands_over_a_vehicle_trimmed_in_wind_without_a_transient(seed: bool) -> None:
    # Given a vehicle hovering on a line, trimmed against a steady 3 m/s² push from the east
    # (a 5–6 m/s wind on the iris): tilted into it, the thrust balancing gravity and push
    push = (0.0, -3.0, 0.0)
    ref, x, thrust = _trimmed_on_a_line(push)
    ctrl = make(_model(), {"rotor_lag_compensation": False, "observer_seed_at_trim": seed}, DT)
    ctrl.engage(0, _est(0, x), thrust)
    err = []
    for i in range(3000):
        out = ctrl.step(i * 1000, _est(i * 1000, x), ref)
        err.append(np.linalg.norm(x[0:3] - np.array([x[0], 0.0, -2.0])))
        x = _rk4(x, out.wrench.thrust_n, np.array(out.wrench.torque_frd_n_m), push)
    if seed:
        # Then d̂ starts at the push, and the vehicle does not move off the line
        assert max(err) < 1e-6  # measured 0.0 (the plant is the model)
    else:
        # without the seed, (17) first sees a 3 m/s² phantom acceleration and levels the vehicle
        assert max(err) > 0.06  # measured 0.175 m


@pytest.mark.parametrize("hold", [True, False])
def test_observer_held_through_a_fix_dropout_does_not_read_the_estimates_drift_and_correction_as_pushes(hold: bool) -> None:
    # Given a vehicle holding a point on a line against a steady 2 m/s² push from the east,
    # the observer at 15/s, and a 0.8 s position-fix dropout from 2.0 s: the estimate's
    # velocity dead-reckons 0.3 m/s off (a ramp, as an accelerometer error integrates) and
    # steps back to the truth when the fix returns (the estimator's correction)
    push = (0.0, -2.0, 0.0)
    ref, x, thrust = _trimmed_on_a_line(push)
    ctrl = make(_model(), {"rotor_lag_compensation": False, "disturbance_observer_rad_s": 15.0,
                           "observer_fix_hold_s": 0.5 if hold else 0.0}, DT)
    ctrl.engage(0, _est(0, x), thrust)
    t_drop, t_back, dv = 2_000_000, 2_800_000, 0.3
    dhat = []
    for i in range(4000):
        t = i * 1000
        e = _est(t, x)
        if t_drop <= t < t_back:  # no fix: the last one's time, the velocity drifting
            drift = dv * (t - t_drop) / (t_back - t_drop)
            e = replace(e, vel_ned_m_s=(e.vel_ned_m_s[0], e.vel_ned_m_s[1] + drift, e.vel_ned_m_s[2]),
                        pos_meas_t_us=t_drop)
        out = ctrl.step(t, e, ref)
        dhat.append(ctrl._dhat[1])
        x = _rk4(x, out.wrench.thrust_n, np.array(out.wrench.torque_frd_n_m), push)
    i_back, i_end = t_back // 1000, (t_back + 500_000) // 1000
    jump = max(abs(d - dhat[i_back - 1]) for d in dhat[i_back:i_end])
    if hold:
        # Then d̂ is held through the dropout and the fix's return: the correction never reaches it
        assert jump == 0.0
        assert abs(dhat[-1] - push[1]) < 0.01  # and it is back at the push after the hold
    else:
        # without the hold, the correction's 0.3 m/s step reads as a push (the d̂ spike)
        assert jump > 0.6  # measured 1.77 m/s²


def test_a_re_engagement_is_not_taken_for_a_fix_dropout() -> None:
    # Given the observer hold on (the gps preset's) and a controller that flew 1 s with a fix
    # every 0.1 s, then was disengaged for 2 s while another controller flew (no steps)
    push = (0.0, -2.0, 0.0)
    ref, x, thrust = _trimmed_on_a_line(push)
    held = make(_model(), {"rotor_lag_compensation": False, "observer_fix_hold_s": 0.5}, DT)
    plain = make(_model(), {"rotor_lag_compensation": False}, DT)

    def fly(ctrl, t0_us: int, n: int) -> list[float]:
        out = []
        for i in range(n):
            t = t0_us + i * 1000
            ctrl.step(t, replace(_est(t, x), pos_meas_t_us=t - t % 100_000), ref)
            out.append(ctrl._dhat[1])
        return out

    for ctrl in (held, plain):
        ctrl.engage(0, _est(0, x), thrust)
        fly(ctrl, 0, 1000)
    # When it is engaged again at 3 s, the fixes arriving as before
    for ctrl in (held, plain):
        ctrl.engage(3_000_000, _est(3_000_000, x), thrust)
    d_held, d_plain = fly(held, 3_000_000, 500), fly(plain, 3_000_000, 500)
    # Then no hold starts (the 2 s without steps were not 2 s without fixes), and the observer
    # runs exactly as without the hold
    assert held._obs_hold_end_us <= 3_000_000
    assert d_held == d_plain
