"""TFL engagement, guards at the singular set, rotor feasibility, config errors; path metrics."""

from __future__ import annotations

import math
from types import SimpleNamespace

import numpy as np
import pytest

from firmware_sim.rotations import quat_from_euler
from mission.flat_reference import FlatReference
from mission.paths import Circle, Line, MotionCommand, MotionMode, PathReference, PiecewiseProfile, YawCommand, YawMode
from qsconfig import SchemaError
from quadsitl.control.base import ControlStatus
from quadsitl.control.model import RotorModel, VehicleModel
from quadsitl.control.tfl import make
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.metrics import PathMetrics


def _model(max_thrust: float = 10.0) -> VehicleModel:
    rotors = tuple(RotorModel(pos_frd_m=(0.3 * math.cos(a), 0.3 * math.sin(a), 0.0), yaw_torque_sign=s,
                              torque_per_thrust_m=1.0, min_thrust_n=0.0, max_thrust_n=max_thrust, time_constant_s=0.02)
                   for a, s in ((0.0, 1), (0.5 * math.pi, -1), (math.pi, 1), (1.5 * math.pi, -1)))
    return VehicleModel(mass_kg=1.0, inertia_kg_m2=((1.0, 0, 0), (0, 1.0, 0), (0, 0, 1.0)), gravity_m_s2=9.8,
                        rotors=rotors, max_tilt_rad=0.6)


def _est(p, roll=0.0, pitch=0.0, yaw=0.0, v=(0.0, 0.0, 0.0), t_us=0) -> StateEstimate:
    return StateEstimate(t_us=t_us, pos_ned_m=p, vel_ned_m_s=v, q_ned_frd=quat_from_euler(roll, pitch, yaw),
                         rate_frd_rad_s=(0.0, 0.0, 0.0), yaw_rad=yaw, pos_meas_ned_m=p, pos_meas_t_us=t_us,
                         heading_meas_rad=yaw, attitude_valid=True, position_valid=True)


LINE = PathReference(path=Line(origin_ned_m=(0.0, 0.0, -3.0), direction_ned=(1.0, 0.0, 0.0)),
                     motion=MotionCommand(mode=MotionMode.SPEED, speed=PiecewiseProfile(values=(1.0,))))
CIRCLE = PathReference(path=Circle(center_ned_m=(0.0, 0.0, -3.0), radius_m=4.0), yaw=YawCommand(mode=YawMode.TANGENT))


def test_engages_bumplessly_at_the_thrust_handed_over() -> None:
    ctrl = make(_model(), {}, 0.002)
    ctrl.engage(0, _est((0.0, 0.1, -3.0)), 9.3)
    out = ctrl.step(0, _est((0.0, 0.1, -3.0)), LINE)
    assert out.status is ControlStatus.OK
    assert out.wrench.thrust_n == pytest.approx(9.3)  # ζ₁ = handed thrust, ζ₂ = 0
    assert dict(out.signals)["xi_transverse_1_m"] == pytest.approx(0.1)
    assert isinstance(out.target, FlatReference) and out.target.pos_ned_m == pytest.approx((0.0, 0.0, -3.0))


def test_engaging_from_zero_thrust_starts_at_hover_thrust() -> None:
    ctrl = make(_model(), {}, 0.002)
    ctrl.engage(0, _est((0.0, 0.0, -3.0)), 0.0)  # ζ₁ = 0 would make D singular at once
    out = ctrl.step(0, _est((0.0, 0.0, -3.0)), LINE)
    assert out.wrench.thrust_n == pytest.approx(9.8)


@pytest.mark.parametrize("est, ref, words", [
    (_est((0.0, 8.0, -3.0)), LINE, "from the path"),
    (_est((0.2, 0.1, -3.0)), CIRCLE, "centre of curvature"),
    (_est((0.0, 0.0, -3.0), roll=0.8), LINE, "tilt"),
    (_est((0.0, 0.0, -3.0)), FlatReference(pos_ned_m=(0.0, 0.0, -3.0)), "PathReference"),
])
def test_cannot_engage_says_why_and_holds_level(est, ref, words: str) -> None:
    ctrl = make(_model(), {}, 0.002)
    ctrl.engage(0, est, 9.8)
    out = ctrl.step(0, est, ref)
    assert out.status is ControlStatus.CANNOT_ENGAGE and words in out.reason
    assert out.wrench.thrust_n > 0.5 * 9.8
    if est.q_ned_frd[1] != 0.0:  # tilted: the hold torque rolls it back toward level
        assert out.wrench.torque_frd_n_m[0] < 0.0


def test_retries_engagement_once_the_vehicle_is_near_the_path() -> None:
    ctrl = make(_model(), {}, 0.002)
    ctrl.engage(0, _est((0.0, 8.0, -3.0)), 9.8)
    assert ctrl.step(0, _est((0.0, 8.0, -3.0)), LINE).status is ControlStatus.CANNOT_ENGAGE
    # engaged (on this 10 N test vehicle the entry reference's first snap, −w⁴ · 1 m, is at its
    # rotor limits: scaled, SATURATED)
    out = ctrl.step(2000, _est((0.0, 1.0, -3.0), t_us=2000), LINE)
    assert out.status in (ControlStatus.OK, ControlStatus.SATURATED), out.reason
    assert out.target is not None and ctrl._engaged


def test_tilt_near_the_singular_attitude_degrades_to_attitude_hold() -> None:
    ctrl = make(_model(), {}, 0.002)
    ctrl.engage(0, _est((0.0, 0.0, -3.0)), 9.8)
    assert ctrl.step(0, _est((0.0, 0.0, -3.0)), LINE).status is ControlStatus.OK
    out = ctrl.step(2000, _est((0.0, 0.0, -3.0), pitch=1.3, t_us=2000), LINE)
    assert out.status is ControlStatus.DEGRADED and "singular" in out.reason


def test_infeasible_rotor_thrusts_scale_the_auxiliary_inputs_into_the_limits() -> None:
    # Given a 2 m offset, no entry reference nor clip, the linear design asks for a roll torque that
    # needs a negative rotor thrust on the paper's vehicle (0 ≤ T ≤ 10 N per rotor)
    model = _model()
    ctrl = make(model, {"transverse_clip_m": 5.0, "entry_filter_rad_s": 0.0,
                        "transverse_poles": [-1.2, -1.6, -2.0, -2.4, -0.8]}, 0.002)  # α well above 0
    est = _est((0.0, 2.0, -3.0))
    ctrl.engage(0, est, 9.8)
    out = ctrl.step(0, est, LINE)
    assert out.status is ControlStatus.SATURATED and "scaled by" in out.reason
    alpha = float(out.reason.rsplit(" ", 1)[1])
    assert 0.0 < alpha < 1.0
    # then the wrench it sends is one the rotors can produce (the limit is met exactly)
    W = np.array([[1.0] * 4, [-r.pos_frd_m[1] for r in model.rotors], [r.pos_frd_m[0] for r in model.rotors],
                  [r.yaw_torque_sign * r.torque_per_thrust_m for r in model.rotors]])
    f = np.linalg.solve(W, [out.wrench.thrust_n, *out.wrench.torque_frd_n_m])
    assert np.all(f >= -1e-9) and np.all(f <= 10.0 + 1e-9) and np.min(f) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("cfg, key", [
    ({"transverse_poles": [-1.0, -2.0]}, "controller_profile"),
    ({"yaw_poles": [-1.0, 2.0]}, "controller_profile"),
    ({"tube_radius": 3.0}, "controller_profile.tube_radius"),
    ({"motion_filter_rad_s": "fast"}, "controller_profile.motion_filter_rad_s"),
])
def test_bad_controller_profiles_name_the_key(cfg: dict, key: str) -> None:
    with pytest.raises(SchemaError) as exc:
        make(_model(), cfg, 0.002)
    assert exc.value.key_path == key


def test_path_metrics_on_a_known_flight() -> None:
    # Given a vehicle 0.1 m outside a circle of radius 4, flying at 2.2 m/s along it (the arc
    # speed at radius 4 is 2.2·4/4.1), nose 0.05 rad off the tangent, and v_ref = 2 m/s
    ref = PathReference(path=Circle(center_ned_m=(0.0, 0.0, -3.0), radius_m=4.0),
                        motion=MotionCommand(mode=MotionMode.SPEED, speed=PiecewiseProfile(values=(2.0,))),
                        yaw=YawCommand(mode=YawMode.TANGENT))
    m = PathMetrics(after_s=1.0)
    for k in range(300):
        t = 0.01 * k
        th = 2.2 * t / 4.1
        pos = (4.1 * math.cos(th), 4.1 * math.sin(th), -3.0)
        vel = (-2.2 * math.sin(th), 2.2 * math.cos(th), 0.0)
        truth = SimpleNamespace(pos_ned_m=pos, vel_ned_m_s=vel, q_ned_frd=quat_from_euler(0.0, 0.0, th + math.pi / 2 + 0.05))
        m.add(t, truth, ref)
    s = m.summary()
    assert s["rms_transverse_err_m"] == pytest.approx(0.1, abs=1e-9)
    assert s["max_transverse_err_m"] == pytest.approx(0.1, abs=1e-9)
    assert s["rms_speed_err_m_s"] == pytest.approx(2.2 * 4.0 / 4.1 - 2.0, abs=1e-9)
    assert s["rms_yaw_err_rad"] == pytest.approx(0.05, abs=1e-9)


def test_cannot_engage_on_the_ground_idles_instead_of_hopping() -> None:
    ctrl = make(_model(), {}, 0.002)
    est = _est((0.0, 0.0, 0.0))  # on the ground at home, the path 3 m up and 8 m away
    far = PathReference(path=Line(origin_ned_m=(0.0, 8.0, -3.0), direction_ned=(1.0, 0.0, 0.0)))
    ctrl.engage(0, est, 0.0)
    out = ctrl.step(0, est, far)
    assert out.status is ControlStatus.CANNOT_ENGAGE and "idle" in out.reason
    assert out.wrench.thrust_n == 0.0


def test_a_new_curve_restarts_the_projection_from_a_global_search() -> None:
    # Given the controller tracking a circle for a while (λ unwrapped past one lap),
    ctrl = make(_model(), {}, 0.002)
    circ = CIRCLE.path
    p = circ.derivs(0.2 * circ.length_m, 0)[0]
    ctrl.engage(0, _est(p), 9.8)
    ctrl.step(0, _est(p), CIRCLE)
    ctrl._lam += 3 * circ.period  # as after three laps
    # when the next piece is another circle through the same point, its λ comes from a fresh
    # search on it (within its first lap), not from the old circle's unwrapped λ
    other = PathReference(path=Circle(center_ned_m=(p[0] - 3.0, p[1], -3.0), radius_m=3.0))
    out = ctrl.step(2000, _est(p, t_us=2000), other)
    lam = dict(out.signals)["path_param"]
    assert -1e-9 <= lam < other.path.period and abs(dict(out.signals)["path_dist_m"]) < 1e-9
