"""Baseline cascaded PID: closed loop on the project's simulator, truth as the estimate (tests/…/plant.py)."""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import pytest

from firmware_sim.rotations import quat_from_euler, quat_to_euler, tilt_rad
from mission.flat_reference import FlatReference
from qsconfig import SchemaError
from quadsitl.control import pid
from quadsitl.control.allocation import Allocator
from quadsitl.control.base import ControlStatus

sys.path.insert(0, str(Path(__file__).parent))
import plant

MODEL = plant.model_of(plant.IRIS)


class Loop:
    """Simulator at 1 kHz, controller at 500 Hz on the true state (a perfect estimator).

    ``profile`` is the vehicle flown, ``model`` what the controller believes (the profile's).
    """

    def __init__(self, profile=plant.IRIS, cfg=None, *, model=None, engage_thrust=None, **plant_kw):
        model = plant.model_of(profile) if model is None else model
        self.model = model
        self.plant = plant.Plant(profile, **plant_kw)
        self.alloc = Allocator(model)
        self.ctrl = pid.make(model, cfg or {}, 0.002)
        self.t_us = 0
        thrust = model.weight_n if engage_thrust is None else engage_thrust
        self.ctrl.engage(0, self.plant.estimate(0), thrust)
        self.cmd = (0.0,) * len(model.rotors)
        self.out = None
        self.log: list[tuple] = []

    def run(self, seconds: float, ref, every=None) -> None:
        end = self.t_us + int(seconds * 1e6)
        while self.t_us < end:
            t = self.t_us
            if t % 2000 == 0:
                r = ref(t * 1e-6) if callable(ref) else ref
                self.out = self.ctrl.step(t, self.plant.estimate(t), r)
                self.cmd = self.alloc.allocate(self.out.wrench)
                self.log.append((t * 1e-6, tuple(self.plant.pos), tuple(self.plant.vel),
                                 self.plant.q, self.out, r))
            self.plant.step(self.cmd)
            self.t_us = t + 1000


HOVER = FlatReference(pos_ned_m=(0.0, 0.0, -2.0))


def test_exact_hover_is_an_equilibrium() -> None:
    loop = Loop(pos=(0.0, 0.0, -2.0))
    loop.run(10.0, HOVER)
    assert math.dist(loop.plant.pos, (0.0, 0.0, -2.0)) < 1e-9  # flown: 4e-17
    assert loop.log[-1][4].wrench.thrust_n == pytest.approx(MODEL.weight_n, rel=1e-6)


def test_recovers_hover_from_a_perturbed_start() -> None:
    # Given 17° roll, −11° pitch, 0.5 rad yaw error and 0.3 m off
    loop = Loop(pos=(0.3, -0.2, -1.8), q=quat_from_euler(0.3, -0.2, 0.5))
    loop.run(5.0, HOVER)
    # Then position and heading converge (flown: 3.2 mm, 1.7 mrad, 0.0013°)
    assert math.dist(loop.plant.pos, (0.0, 0.0, -2.0)) < 0.01
    assert abs(quat_to_euler(loop.plant.q)[2]) < 0.005
    assert tilt_rad(loop.plant.q) < math.radians(0.004)


def test_five_metre_step_settles_without_overshoot_within_limits() -> None:
    loop = Loop(pos=(0.0, 0.0, -2.0))
    loop.run(8.0, FlatReference(pos_ned_m=(5.0, 0.0, -2.0)))
    xs = [e[1][0] for e in loop.log]
    # overshoot under 1.5 mm, within 1.5 cm from 2.5 s on, altitude held within 10 cm
    # (flown: 0.56 mm, 5.6 mm, 3.3 cm)
    assert max(xs) - 5.0 < 0.0015
    assert all(abs(e[1][0] - 5.0) < 0.015 for e in loop.log if e[0] >= 2.5)
    assert max(abs(e[1][2] + 2.0) for e in loop.log) < 0.10
    # tilt: the setpoint never exceeds the limit; the attitude overshoots it by < 1.5° (0.63°)
    lim = MODEL.max_tilt_rad
    assert max(dict(e[4].signals)["tilt_sp_rad"] for e in loop.log) <= lim + 1e-9
    assert max(tilt_rad(e[3]) for e in loop.log) < lim + math.radians(1.5)
    assert any(e[4].status is ControlStatus.SATURATED for e in loop.log)


@pytest.mark.parametrize("dz", [-10.0, 10.0])
def test_vertical_steps_respect_thrust_and_speed_limits(dz: float) -> None:
    loop = Loop(pos=(0.0, 0.0, -12.0))
    loop.run(1.0, FlatReference(pos_ned_m=(0.0, 0.0, -12.0)))
    loop.log.clear()
    target = -12.0 + dz
    loop.run(9.0, FlatReference(pos_ned_m=(0.0, 0.0, target)))
    c = loop.ctrl
    thrusts = [e[4].wrench.thrust_n for e in loop.log]
    assert max(thrusts) <= c.thrust_max_n + 1e-9 and min(thrusts) >= c.thrust_min_n - 1e-9
    # the limit was reached, not just respected
    if dz < 0:
        assert max(thrusts) == pytest.approx(c.thrust_max_n)
    else:
        assert min(thrusts) == pytest.approx(c.thrust_min_n)
    cfg = c.cfg
    vz = [e[2][2] for e in loop.log]
    assert min(vz) > -cfg.vel_max_up_m_s - 0.2 and max(vz) < cfg.vel_max_down_m_s + 0.2
    assert abs(loop.plant.pos[2] - target) < 0.0015  # flown: 3e-8 (up), 0.46 mm (down)
    assert max(abs(z - target) for z in (e[1][2] for e in loop.log)) <= abs(dz) + 1e-6  # no undershoot past the start
    assert (min if dz < 0 else max)(e[1][2] for e in loop.log) == pytest.approx(target, abs=0.0015)  # overshoot


def test_integrators_remove_a_model_error() -> None:
    # The vehicle is 15 % heavier than the controller believes and pushed by a 1 N side force
    # (a steady east wind whose drag on the still vehicle is 1 N)
    loop = Loop(plant.scaled(plant.IRIS, mass=1.15), model=MODEL, pos=(0.0, 0.0, -2.0))
    loop.plant.set_wind((0.0, plant.wind_for_force(plant.IRIS, 1.0, 1), 0.0))
    loop.run(12.0, HOVER)
    assert math.dist(loop.plant.pos, (0.0, 0.0, -2.0)) < 0.001  # flown: 0.34 mm
    _, ivy, ivz = loop.ctrl.velocity_integrator_m_s2
    # the integrators hold the missing accelerations (in the model's mass; flown: 2.4 %, 0.5 %)
    assert ivz == pytest.approx(-0.15 * MODEL.gravity_m_s2 / 1.15 * 1.15, rel=0.05)
    assert ivy == pytest.approx(-1.0 / (1.15 * MODEL.mass_kg) * 1.15, rel=0.015)


def test_vertical_anti_windup_while_thrust_saturates() -> None:
    # Given a vehicle held down (every rotor at 49 % loss: full thrust is 98 % of the weight)
    # for 4 s, asked to climb; high enough not to reach the ground meanwhile
    loop = Loop(pos=(0.0, 0.0, -10.0))
    full_n = sum(r.max_thrust_n for r in MODEL.rotors)
    loop.plant.set_thrust_loss(1.0 - 0.98 * MODEL.weight_n / full_n)
    loop.run(4.0, FlatReference(pos_ned_m=(0.0, 0.0, -11.0)))
    assert loop.plant.pos[2] > -9.0  # it sank (7.5 m: it can only fall faster)
    c = loop.ctrl
    assert all(e[4].status is ControlStatus.SATURATED for e in loop.log[-100:])
    # Then the vertical integrator did not wind up while the thrust was at its limit
    assert abs(c.velocity_integrator_m_s2[2]) < 1e-9  # flown: 0, frozen
    # When released, the climb back to 11 m does not overshoot (flown: 0.4 mm short)
    loop.plant.set_thrust_loss(0.0)
    loop.log.clear()
    loop.run(6.0, FlatReference(pos_ned_m=(0.0, 0.0, -11.0)))
    assert min(e[1][2] for e in loop.log) > -11.0015
    assert abs(loop.plant.pos[2] + 11.0) < 0.0015


def test_horizontal_anti_windup_against_an_overpowering_push() -> None:
    # A side force the tilt limit cannot fully counter for 4 s, then gone
    loop = Loop(pos=(0.0, 0.0, -2.0))
    # 15 N of drag on the still vehicle (a 14.6 m/s wind): needs ~45° against 35° allowed
    loop.plant.set_wind((0.0, plant.wind_for_force(plant.IRIS, 15.0, 1), 0.0))
    loop.run(3.0, HOVER)
    c = loop.ctrl
    assert all(abs(v) <= c.cfg.vel_i_max_xy_m_s2 + 1e-12 for v in c.velocity_integrator_m_s2[:2])
    loop.plant.set_wind((0.0, 0.0, 0.0))
    loop.log.clear()
    loop.run(8.0, HOVER)
    # it returns without a large overshoot to the other side
    assert min(e[1][1] for e in loop.log) > -0.03  # flown: 9 mm
    assert math.dist(loop.plant.pos, (0.0, 0.0, -2.0)) < 0.004  # flown: 1.3 mm


def test_engage_reproduces_the_current_thrust() -> None:
    for thrust, ref in ((0.9 * MODEL.weight_n, HOVER), (MODEL.weight_n, FlatReference(pos_ned_m=(0.0, 0.0, -7.0)))):
        loop = Loop(pos=(0.0, 0.0, -2.0), engage_thrust=thrust)
        out = loop.ctrl.step(0, loop.plant.estimate(0), ref)
        assert out.wrench.thrust_n == pytest.approx(thrust, rel=1e-9)
    # and the 5 m climb asked at engage still happens: the transfer term fades out
    loop.run(4.0, ref)
    assert abs(loop.plant.pos[2] + 7.0) < 0.005  # flown: 1.7 mm


def test_engage_from_idle_rotors_clamps_to_the_thrust_range() -> None:
    loop = Loop(pos=(0.0, 0.0, -2.0), engage_thrust=0.0)
    out = loop.ctrl.step(0, loop.plant.estimate(0), HOVER)
    assert out.wrench.thrust_n == pytest.approx(loop.ctrl.thrust_min_n)
    loop.run(6.0, HOVER)
    assert math.dist(loop.plant.pos, (0.0, 0.0, -2.0)) < 0.02


def test_circle_with_feed_forward_is_tracked_closely() -> None:
    r, w = 2.0, 1.0  # 2 m/s, 2 m/s² centripetal

    def circle(t: float) -> FlatReference:
        c, s = math.cos(w * t), math.sin(w * t)
        return FlatReference(pos_ned_m=(r * c, r * s, -2.0), vel_ned_m_s=(-r * w * s, r * w * c, 0.0),
                             acc_ned_m_s2=(-r * w * w * c, -r * w * w * s, 0.0),
                             jerk_ned_m_s3=(r * w**3 * s, -r * w**3 * c, 0.0),
                             yaw_rad=w * t, yaw_rate_rad_s=w)

    loop = Loop(pos=(r, 0.0, -2.0), vel=(0.0, r * w, 0.0))
    loop.run(10.0, circle)
    late = [e for e in loop.log if e[0] > 4.0]
    err = max(math.dist(e[1], e[5].pos_ned_m) for e in late)
    assert err < 0.08  # 5.5 cm flown: the Iris's drag (1.2 N at 2 m/s) turns with the heading
    assert all(e[4].target is e[5] for e in late)  # target = the reference it steers to


def test_yaw_step_keeps_position() -> None:
    loop = Loop(pos=(0.0, 0.0, -2.0))
    loop.run(4.0, FlatReference(pos_ned_m=(0.0, 0.0, -2.0), yaw_rad=2.5))
    assert quat_to_euler(loop.plant.q)[2] == pytest.approx(2.5, abs=0.01)
    assert max(math.dist(e[1], (0.0, 0.0, -2.0)) for e in loop.log) < 0.02


def test_rate_loop_is_robust_to_inertia_error() -> None:
    # The plant's inertia 1.5× what the controller believes, slower motors: no limit cycle
    heavy = plant.scaled(plant.IRIS, inertia=1.5, time_constant_s=0.03)
    loop = Loop(heavy, model=MODEL, pos=(0.0, 0.0, -2.0), q=quat_from_euler(0.3, -0.2, 0.5))
    loop.run(6.0, FlatReference(pos_ned_m=(1.0, 0.0, -2.0)))
    assert max(abs(v) for v in loop.plant.w) < 0.003  # flown: 1.1 mrad/s
    assert math.dist(loop.plant.pos, (1.0, 0.0, -2.0)) < 0.006  # flown: 2.1 mm


def test_profile_is_validated_with_key_paths() -> None:
    c = pid.make(MODEL, {"vel_p_xy": 3.0, "tilt_max_deg": 20.0}, 0.002)
    assert c.cfg.vel_p_xy == 3.0 and c.tilt_max_rad == pytest.approx(math.radians(20.0))
    with pytest.raises(SchemaError, match=r"controller_profile\.vel_pxy"):
        pid.make(MODEL, {"vel_pxy": 3.0}, 0.002)
    with pytest.raises(SchemaError, match="controller_profile: thrust_max_frac"):
        pid.make(MODEL, {"thrust_max_frac": 1.5}, 0.002)
    with pytest.raises(SchemaError, match=r"controller_profile\.rate_p_rp"):
        pid.make(MODEL, {"rate_p_rp": "fast"}, 0.002)


# --------------------------------------------------------------------------- on the real plant


def _fly_iris(source, seconds: float, ref: FlatReference, seed: int = 3):
    """Simulator (Iris profile, its sensor noise) → Estimator → PID → allocation, in lockstep."""
    from firmware_sim.bus import ActuatorCommand, SensorId
    from firmware_sim.profile import load_vehicle_profile
    from firmware_sim.simulator import Simulator
    from quadsitl.estimation.estimator import Estimator, EstimatorConfig

    prof = load_vehicle_profile("iris")
    model = plant.model_of(prof)
    sim = Simulator(prof, seed=seed, position_source=source)
    est = Estimator(EstimatorConfig(gravity_m_s2=prof.gravity_m_s2))
    ctrl = pid.make(model, {}, 0.002)
    alloc = Allocator(model)
    periods = [(sid, sim.sensor_period_us(sid)) for sid in SensorId if sim.sensor_period_us(sid)]
    feed = {SensorId.IMU: est.on_imu, SensorId.POSITION: est.on_position,
            SensorId.BARO: est.on_baro, SensorId.MAG: est.on_mag}
    cmd = ActuatorCommand(t_us=0, rotor_thrust_n=(0.0,) * 4)
    e = est.estimate(0)
    ctrl.engage(0, e, 0.0)
    log = []
    for t in range(0, int(seconds * 1e6), sim.physics_period_us):
        for sid, p in periods:
            if t % p == 0:
                s = sim.poll(sid, t)
                if s is not None:
                    feed[sid](s)
        if t % 4000 == 0:
            e = est.estimate(t)
        if t % 2000 == 0:
            out = ctrl.step(t, e, ref)
            cmd = ActuatorCommand(t_us=t, rotor_thrust_n=alloc.allocate(out.wrench))
            tr = sim.truth
            log.append((t * 1e-6, tr, e))
        sim.step_physics(t, cmd)
    return log


# GPS: 0.5 m noise at 10 Hz, 100 ms late; the high gains that track the mocap helix to 2 cm
# answer its estimate error with some tilt (up to ~13° during the climb)
@pytest.mark.parametrize("source, pos_tol, est_tol, tilt_deg", [("mocap", 0.005, 0.002, 3.0),
                                                                 ("gps", 0.3, 0.2, 20.0)])
def test_takes_off_and_holds_hover_on_the_iris_simulator(source, pos_tol, est_tol, tilt_deg) -> None:
    from firmware_sim.bus import FixKind

    log = _fly_iris(FixKind(source), 12.0, HOVER)
    late = [(tr, e) for t, tr, e in log if t >= 6.0]
    rms = math.sqrt(sum(math.dist(tr.pos_ned_m, HOVER.pos_ned_m) ** 2 for tr, _ in late) / len(late))
    est_rms = math.sqrt(sum(math.dist(tr.pos_ned_m, e.pos_ned_m) ** 2 for tr, e in late) / len(late))
    assert rms < pos_tol and est_rms < est_tol
    assert all(e.attitude_valid and e.position_valid for _, e in late)
    assert max(tilt_rad(tr.q_ned_frd) for _, tr, _ in log) < math.radians(tilt_deg)


# --------------------------------------------------------------------------- paths, authority


def _path_ref(path, **motion):
    from mission.paths import MotionCommand, PathReference, PiecewiseProfile, YawCommand, YawMode

    mode = motion.pop("mode")
    if mode == "speed":
        mc = MotionCommand(speed=PiecewiseProfile(values=(motion["speed"],)))
    else:
        from mission.paths import MotionMode

        mc = MotionCommand(mode=MotionMode.POINT, target_s_m=motion["target_s"])
    return PathReference(path=path, motion=mc, yaw=YawCommand(mode=YawMode.TANGENT))


def test_flies_a_path_reference_by_tracking_its_projection() -> None:
    from mission.paths import Circle

    circle = Circle(center_ned_m=(0.0, 0.0, -2.0), radius_m=3.0)
    ref = _path_ref(circle, mode="speed", speed=2.0)
    # starts 1 m outside the circle and below it: approach first, then fly along
    loop = Loop(pos=(4.0, 0.0, -1.5))
    loop.run(14.0, ref)
    late = [e for e in loop.log if e[0] > 6.0]
    dist = [abs(math.hypot(e[1][0], e[1][1]) - 3.0) + abs(e[1][2] + 2.0) for e in late]
    speed = [math.hypot(e[2][0], e[2][1]) for e in late]
    assert max(dist) < 0.03
    # 1.91 m/s flown: the baseline has no drag feed-forward, and the Iris's drag turns with
    # the path, faster than the velocity integrators follow
    assert sum(speed) / len(speed) == pytest.approx(2.0, abs=0.12)
    # the target is a point of the path, the heading its tangent
    for e in late[::50]:
        tgt = e[4].target
        assert math.hypot(tgt.pos_ned_m[0], tgt.pos_ned_m[1]) == pytest.approx(3.0, abs=1e-6)
        assert abs(math.remainder(quat_to_euler(e[3])[2] - tgt.yaw_rad, 2 * math.pi)) < 0.05


def test_point_mode_stops_at_the_arc_length_target() -> None:
    from mission.paths import Line

    line = Line(origin_ned_m=(0.0, 0.0, -2.0), direction_ned=(1.0, 1.0, 0.0))
    loop = Loop(pos=(0.0, 0.0, -2.0))
    loop.run(10.0, _path_ref(line, mode="point", target_s=6.0))
    p = loop.plant.pos
    assert math.dist(p, (6.0 / math.sqrt(2.0), 6.0 / math.sqrt(2.0), -2.0)) < 0.02
    s = [(e[1][0] + e[1][1]) / math.sqrt(2.0) for e in loop.log]
    assert max(s) < 6.02  # no overshoot past the target (flown: 5.99)


def test_a_new_path_is_projected_afresh_not_from_the_last_ones_lambda() -> None:
    # Given the baseline flying a line out to 17 m (λ = 17 there: on the 18.8 m circle that
    # follows, as a mission's spline run then circle, a warm start near the lap's end)
    from mission.paths import Circle, Line, project

    line = Line(origin_ned_m=(0.0, 0.0, -2.0), direction_ned=(1.0, 0.0, 0.0))
    loop = Loop(pos=(0.0, 0.0, -2.0))
    loop.run(14.0, _path_ref(line, mode="point", target_s=17.0))
    assert math.dist(loop.plant.pos, (17.0, 0.0, -2.0)) < 0.05
    # When it is handed a closed circle starting there, to fly one lap and stop at its end
    circle = Circle(center_ned_m=(17.0, 3.0, -2.0), radius_m=3.0, start_angle_rad=1.5 * math.pi)
    lap = circle.length_m
    n0 = len(loop.log)
    loop.run((lap - 3.0) / 2.0, _path_ref(circle, mode="speed", speed=2.0))  # to 2-3 m short of the end
    loop.run(6.0, _path_ref(circle, mode="point", target_s=lap))
    # Then it flew the lap forward once and stopped at the end (it used to keep the line's λ,
    # take the circle's branch a lap on, and fly the lap back at full speed to stop there)
    lam, s = None, []
    for e in loop.log[n0::50]:  # every 0.1 s
        lam = project(circle, e[1], lam).lam
        s.append(lam)
    assert min(s) > -0.5 and max(s) < lap + 0.5, (min(s), max(s))
    assert min(b - a for a, b in zip(s, s[1:])) > -0.02  # never backwards (flown: −0.2 mm per 0.1 s at worst)
    assert math.dist(loop.plant.pos, (17.0, 0.0, -2.0)) < 0.1  # flown: 3.4 cm


def test_gains_scale_down_with_control_authority() -> None:
    # The TFL paper's vehicle: 1 kg, I = 1 kg m², + layout with 0.3 m arms, 4 × 10 N
    from firmware_sim.profile import load_vehicle_profile

    tfl_profile = load_vehicle_profile("tfl-paper")
    tfl = plant.model_of(tfl_profile)
    c = pid.make(tfl, {}, 0.002)
    # roll authority at hover: rotors 2 and 4 (y = ±L) share the roll torque; without airmode
    # rotor 2 reaches 0 N from its hover 2.45 N first: τ = 2 L T_h = 1.47 N m, α = τ / I_x
    assert c.authority_rad_s2 == pytest.approx(2 * 0.3 * (9.8 / 4) / 1.0, rel=1e-9)
    assert c.gain_scale == pytest.approx(math.sqrt(c.authority_rad_s2 / 50.0))
    assert c.cfg.rate_p_rp == pytest.approx(25.0 * c.gain_scale)
    assert pid.make(MODEL, {}, 0.002).gain_scale == 1.0
    assert pid.make(tfl, {"auto_scale": False}, 0.002).cfg.rate_p_rp == 25.0
    # and it flies: a 2 m step from a perturbed start, no oscillation at the end
    loop = Loop(tfl_profile, pos=(0.0, 0.0, -2.0), q=quat_from_euler(0.1, 0.0, 0.0))
    loop.run(15.0, FlatReference(pos_ned_m=(2.0, 0.0, -2.0)))
    assert math.dist(loop.plant.pos, (2.0, 0.0, -2.0)) < 0.04  # flown: 1.4 cm
    assert max(abs(v) for v in loop.plant.w) < 0.001  # flown: 0.22 mrad/s


def test_without_a_position_fix_it_holds_level_and_altitude() -> None:
    loop = Loop(pos=(0.0, 0.0, -2.0))
    lost = dataclasses.replace(loop.plant.estimate(0), position_valid=False)
    # Given a far horizontal reference but no valid position: no tilt is commanded
    est = dataclasses.replace(lost, pos_ned_m=(0.0, 0.0, -2.5))
    for k in range(250):  # 0.5 s: the engage transfer term has faded
        out = loop.ctrl.step(2000 * k, est, FlatReference(pos_ned_m=(10.0, 5.0, -2.0)))
    assert out.status is ControlStatus.DEGRADED and "position" in out.reason
    # level to rounding: the Iris's rotors are not symmetric, acos(1 − ε) is 1.5e-8
    assert dict(out.signals)["tilt_sp_rad"] < 1e-7
    assert out.wrench.thrust_n < MODEL.weight_n  # still correcting altitude (0.5 m too high)
    assert loop.ctrl.velocity_integrator_m_s2[:2] == (0.0, 0.0)


def test_closed_spline_is_flown_through_its_closing_point_without_stopping() -> None:
    # Given a closed spline ellipse (8 m × 4 m semi-axes), started on it at its first point
    from mission.paths import WaypointSpline, project

    pts = tuple((8.0 * math.cos(a), 4.0 * math.sin(a), -2.0)
                for a in (2.0 * math.pi * k / 8 for k in range(8)))
    ellipse = WaypointSpline(waypoints_ned_m=pts + (pts[0],), closed=True)
    lap_m = ellipse.length_m
    loop = Loop(pos=pts[0])
    # When the baseline flies it at 2 m/s for 1.4 laps
    loop.run(1.4 * lap_m / 2.0, _path_ref(ellipse, mode="speed", speed=2.0))
    # Then it crosses the closing point at speed (it used to stop there for ≈ 12 s: the
    # projection was clamped to one lap's parameter range, and the end of an open curve
    # stopped the along-path speed) and ends beyond it, as far along as it should be
    lam, s = None, []
    for e in loop.log[::10]:
        lam = project(ellipse, e[1], lam).lam
        s.append((e[0], ellipse.arc_length(lam)))
    t_close = next(t for t, sm in s if sm >= lap_m)
    assert t_close < lap_m / 2.0 + 2.0
    near = [math.hypot(e[2][0], e[2][1]) for e in loop.log if abs(e[0] - t_close) < 1.0]
    assert min(near) > 1.8
    # 2.0 m short flown: 4 % slower along the path in the Iris's drag (as on the circle above)
    assert s[-1][1] == pytest.approx(1.4 * lap_m, abs=3.0)
