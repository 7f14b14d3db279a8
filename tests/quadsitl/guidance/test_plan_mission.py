"""plan_mission: items reached where and when planned, holds, paths for TFL, slow-downs, refusals."""

from __future__ import annotations

import dataclasses
import math

import pytest

from mission.feasibility import Limits
from mission.flat_reference import FlatReference
from mission.geo import GeoPoint, geodetic_from_ned
from mission.mavlink_items import Cmd, Frame, MissionItem
from mission.paths import MotionMode, PathReference
from quadsitl.guidance.mission import MissionParams, PlanError, plan_mission
from quadsitl.guidance.settings import LAND_FINAL_ALT_M

HOME = GeoPoint(lat_deg=47.3977418, lon_deg=8.5455939, alt_amsl_m=488.0)
LIM = Limits(mass_kg=1.0, gravity_m_s2=9.81, max_thrust_n=20.0)


def local(seq, cmd, n, e, alt, **kw):
    return MissionItem(seq=seq, frame=Frame.LOCAL_NED, command=cmd, x=round(n * 1e4), y=round(e * 1e4), z=-alt, **kw)


def glob(seq, cmd, n, e, alt, **kw):
    lat, lon, _ = geodetic_from_ned((n, e, 0.0), HOME)
    return MissionItem(seq=seq, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=cmd, x=round(lat * 1e7),
                       y=round(lon * 1e7), z=alt, **kw)


def do(seq, cmd, *p):
    params = dict(zip(("param1", "param2", "param3", "param4"), p))
    return MissionItem(seq=seq, frame=Frame.MISSION, command=cmd, **params)


SQUARE = [(10.0, 0.0), (10.0, 10.0), (0.0, 10.0), (0.0, 0.0)]


def square(hold=1.0):
    items = [MissionItem(seq=0, frame=6, command=Cmd.NAV_TAKEOFF, z=5.0)]
    items += [glob(1 + k, Cmd.NAV_WAYPOINT, n, e, 5.0, param1=hold) for k, (n, e) in enumerate(SQUARE)]
    items.append(do(5, Cmd.NAV_LAND))
    return items


def test_square_reaches_each_waypoint_at_its_planned_time_and_holds_there():
    plan = plan_mission(square(hold=2.0), home=HOME, limits=LIM)
    reached = dict(plan.reached)
    assert sorted(reached) == list(range(6))
    for k, (n, e) in enumerate(SQUARE):
        t = reached[1 + k]
        for dt in (0.0, 1.0, 2.0):  # at rest on the waypoint for the whole hold
            ctrl, ref = plan.setpoint(t + dt)
            assert ctrl == "gpi" and isinstance(ref, FlatReference)
            assert ref.pos_ned_m == pytest.approx((n, e, -5.0), abs=6e-3)  # 1e-7° of latitude is 1.1 cm
            assert math.hypot(*ref.vel_ned_m_s) < 1e-6
    # the plan ends above the landing point, where the commander lands (Land step, QS_CTRL_GND)
    assert plan.lands and plan.end_pos_ned_m[2] == pytest.approx(-LAND_FINAL_ALT_M)
    assert plan.current_seq(reached[2] + 0.01) == 3
    # where each is reached, with NAV_ACC_RAD's default radius; each hold is a rest (starts on arrival)
    marks = {m.seq: m for m in plan.marks}
    for k, (n, e) in enumerate(SQUARE):
        m = marks[1 + k]
        assert m.pos_ned_m == pytest.approx((n, e, -5.0), abs=6e-3) and m.accept_m == 10.0 and m.alt_accept_m == 0.8
        assert any(abs(r - m.t_s) < 1e-9 for r in plan.rests_s)
    assert marks[5].pos_ned_m == pytest.approx(plan.end_pos_ned_m) and plan.rests_s[-1] == plan.duration_s


def test_setpoints_are_continuous_over_the_whole_mission():
    plan = plan_mission(square(hold=0.0), home=HOME, limits=LIM)
    prev = plan.setpoint(0.0)[1]
    dt = 0.01
    for k in range(1, int(plan.duration_s / dt)):
        r = plan.setpoint(k * dt)[1]
        assert math.dist(r.pos_ned_m, prev.pos_ned_m) < 6.0 * dt
        assert math.dist(r.vel_ned_m_s, prev.vel_ned_m_s) < 4.0 * dt
        prev = r


def test_cruise_speed_and_change_speed_are_respected():
    items = square(hold=0.0)
    slow = items[:1] + [do(1, Cmd.DO_CHANGE_SPEED, 1.0, 1.5)] + [
        MissionItem(**{**{f: getattr(it, f) for f in it.__slots__}, "seq": it.seq + 1}) for it in items[1:]]
    fast_plan = plan_mission(items, home=HOME, limits=LIM, params=MissionParams(cruise_speed_m_s=4.0))
    slow_plan = plan_mission(slow, home=HOME, limits=LIM, params=MissionParams(cruise_speed_m_s=4.0))
    assert fast_plan.report.peak_speed_m_s <= 4.0 + 1e-3
    assert slow_plan.report.peak_speed_m_s == pytest.approx(1.5, rel=0.01)
    assert slow_plan.duration_s > 1.5 * fast_plan.duration_s


def test_infeasible_speed_is_time_scaled_and_reported():
    weak = Limits(mass_kg=1.0, gravity_m_s2=9.81, max_thrust_n=11.0, max_tilt_rad=math.radians(10))
    plan = plan_mission(square(hold=0.0), home=HOME, limits=weak, params=MissionParams(cruise_speed_m_s=10.0, acc_hor_m_s2=10.0))
    assert any("slowed" in n for n in plan.statustexts)
    assert plan.report.peak_tilt_rad <= weak.usable_tilt_rad + 1e-3
    assert plan.report.peak_thrust_n <= weak.usable_thrust_n + 1e-6


def test_a_vehicle_that_cannot_hover_is_refused():
    with pytest.raises(PlanError, match="cannot"):
        plan_mission(square(), home=HOME, limits=Limits(mass_kg=3.0, max_thrust_n=20.0))


def test_items_after_a_landing_are_refused():
    items = square() + [glob(6, Cmd.NAV_WAYPOINT, 1.0, 1.0, 3.0)]
    with pytest.raises(PlanError) as err:
        plan_mission(items, home=HOME, limits=LIM)
    assert err.value.seq == 6


PAPER_X = [0.0, 5.0, 10.0, 15.0, 20.0, 25.0, 30.0]


def paper_items():
    items = [MissionItem(seq=0, frame=6, command=Cmd.NAV_TAKEOFF, z=3.0),
             do(1, Cmd.USER_4_CONTROLLER, 2.0),
             do(2, Cmd.USER_2_SPEED_PROFILE, 1.0, 20.0),
             do(3, Cmd.USER_2_SPEED_PROFILE, 0.0, 20.0),
             do(4, Cmd.USER_2_SPEED_PROFILE, -1.0),
             do(5, Cmd.USER_3_YAW_PROFILE, 2.0, 0.0, math.degrees(1.0), 1.0)]
    items += [local(6 + k, Cmd.NAV_SPLINE_WAYPOINT, x, 0.002 * x * x, 3.0) for k, x in enumerate(PAPER_X)]
    return items


def test_paper_profile_runs_forward_stops_then_reverses_to_the_start():
    plan = plan_mission(paper_items(), home=HOME, limits=LIM)
    t_path = dict(plan.reached)[6]
    ctrl, ref = plan.setpoint(t_path + 1.0, mission_start_s=100.0)
    assert ctrl == "tfl" and isinstance(ref, PathReference)
    assert ref.start_t_s == pytest.approx(100.0 + t_path)
    assert ref.motion_at(ref.start_t_s + 10.0) == (MotionMode.SPEED, 1.0)
    assert ref.motion_at(ref.start_t_s + 30.0) == (MotionMode.SPEED, 0.0)
    assert ref.motion_at(ref.start_t_s + 45.0) == (MotionMode.SPEED, -1.0)
    # 20 m out, 20 s stop, back at 1 m/s: at the start again 60 s after the path began
    _, end = plan.setpoint(t_path + 60.5, mission_start_s=100.0)
    assert end.motion.mode is MotionMode.POINT and end.motion.target_s_m == pytest.approx(0.0, abs=1e-6)
    # the waypoint at x = 15 m is passed first after ~15 s at 1 m/s
    assert dict(plan.reached)[9] - t_path == pytest.approx(15.0, abs=0.2)


def test_spline_path_respects_curvature_against_tilt():
    # A tight circle at a high cruise speed must be slowed: v² κ ≤ g tan(tilt)
    items = [MissionItem(seq=0, frame=6, command=Cmd.NAV_TAKEOFF, z=3.0),
             local(1, Cmd.USER_1_PATH_CIRCLE, 0.0, 0.0, 3.0, param1=2.0, param3=1.0)]
    plan = plan_mission(items, home=HOME, limits=LIM, params=MissionParams(cruise_speed_m_s=8.0))
    assert any("curvature" in n for n in plan.statustexts)
    v_allow = math.sqrt(9.81 * math.tan(LIM.usable_tilt_rad) * 2.0)
    assert plan.report.peak_speed_m_s == pytest.approx(v_allow, rel=1e-6)
    ctrl, _ = plan.setpoint(dict(plan.reached)[0] + 8.0)
    assert ctrl in ("tfl", "gpi")


def test_circle_is_refused_when_gpi_is_chosen():
    items = [do(0, Cmd.USER_4_CONTROLLER, 1.0), local(1, Cmd.USER_1_PATH_CIRCLE, 0.0, 0.0, 3.0, param1=2.0)]
    with pytest.raises(PlanError, match=r"path controller.*USER_4 chose gpi"):
        plan_mission(items, home=HOME, limits=LIM)
    with pytest.raises(PlanError, match="QS_CTRL chose gpi"):
        plan_mission([dataclasses.replace(items[1], seq=0)], home=HOME, limits=LIM,
                     params=MissionParams(controller="gpi"))


MIXED = [MissionItem(seq=0, frame=6, command=Cmd.NAV_TAKEOFF, z=3.0),
         local(1, Cmd.NAV_WAYPOINT, 6.0, 0.0, 3.0), local(2, Cmd.NAV_WAYPOINT, 6.0, 6.0, 3.0),
         local(3, Cmd.NAV_SPLINE_WAYPOINT, 0.0, 6.0, 3.0), local(4, Cmd.NAV_SPLINE_WAYPOINT, -4.0, 2.0, 3.0),
         local(5, Cmd.NAV_SPLINE_WAYPOINT, 0.0, 0.0, 3.0)]


@pytest.mark.parametrize("choice, traj, path, paths", [
    ("paper", "gpi", "tfl", 1),  # the default: GPI trajectories, TFL paths
    ("pid", "pid", "pid", 1),  # the baseline flies the same pieces
    ("gpi", "gpi", None, 0),  # spline runs become trajectory knots
    ("tfl", "gpi", "tfl", 1),  # waypoint runs become paths too (one path with the splines)
])
def test_the_controller_choice_says_who_flies_trajectories_and_paths(choice, traj, path, paths):
    from quadsitl.control.registry import RefKind, check_flies
    from quadsitl.guidance.paths import PathPiece

    plan = plan_mission(MIXED, home=HOME, limits=LIM, params=MissionParams(controller=choice))
    path_pieces = [p.controller for p in plan.pieces if isinstance(p.body, PathPiece)]
    assert {p.controller for p in plan.pieces if not isinstance(p.body, PathPiece)} == {traj}
    assert path_pieces == [path] * paths
    for k in range(int(plan.duration_s) + 3):  # every setpoint's reference fits its controller
        ctrl, ref = plan.setpoint(float(k))
        check_flies(ctrl, RefKind.PATH if isinstance(ref, PathReference) else RefKind.TRAJECTORY)


def test_condition_yaw_turns_in_place_and_locks_the_heading():
    items = [MissionItem(seq=0, frame=6, command=Cmd.NAV_TAKEOFF, z=3.0),
             do(1, Cmd.CONDITION_YAW, 90.0, 30.0, 0.0, 0.0),
             local(2, Cmd.NAV_WAYPOINT, 10.0, 0.0, 3.0)]
    plan = plan_mission(items, home=HOME, limits=LIM)
    t_turn = dict(plan.reached)[1]
    assert plan.setpoint(t_turn)[1].yaw_rad == pytest.approx(math.pi / 2)
    t_wp = dict(plan.reached)[2]
    for t in (t_turn + 1.0, 0.5 * (t_turn + t_wp), t_wp):
        assert plan.setpoint(t)[1].yaw_rad == pytest.approx(math.pi / 2, abs=1e-6)


def test_change_speed_between_fly_through_waypoints_changes_speed_without_stopping():
    items = [MissionItem(seq=0, frame=6, command=Cmd.NAV_TAKEOFF, z=5.0),
             local(1, Cmd.NAV_WAYPOINT, 20.0, 0.0, 5.0),
             do(2, Cmd.DO_CHANGE_SPEED, 1.0, 1.0),
             local(3, Cmd.NAV_WAYPOINT, 40.0, 0.0, 5.0)]
    plan = plan_mission(items, home=HOME, limits=LIM, params=MissionParams(cruise_speed_m_s=4.0))
    reached = dict(plan.reached)
    assert reached[2] == reached[1]  # the speed change happens at the waypoint before it
    t1, t3 = reached[1], reached[3]
    at_wp = plan.setpoint(t1)[1]
    assert math.hypot(*at_wp.vel_ned_m_s) > 0.5  # flown through, not stopped
    first = max(math.hypot(*plan.setpoint(t1 * k / 200)[1].vel_ned_m_s) for k in range(200))
    second = max(math.hypot(*plan.setpoint(t1 + (t3 - t1) * k / 200)[1].vel_ned_m_s) for k in range(1, 200))
    assert first <= 4.0 + 1e-3 and second <= 1.0 + 2e-2  # each segment within its own speed
    assert second == pytest.approx(1.0, rel=0.05) or first == pytest.approx(4.0, rel=0.01)


def test_a_path_is_reached_knot_by_knot_along_its_arc_length_and_rests_at_its_ends():
    plan = plan_mission(paper_items(), home=HOME, limits=LIM)
    i = next(k for k, p in enumerate(plan.pieces) if p.controller == "tfl")
    body, start = plan.pieces[i].body, plan.starts_s[i]
    assert start in plan.rests_s and start + body.t_motion_s in plan.rests_s  # the path waits at both ends
    on_path = [m for m in plan.marks if m.piece == i]
    assert len(on_path) >= 2 and on_path[0].s_m == 0.0
    assert [m.s_m for m in on_path] == sorted(m.s_m for m in on_path)
    for m in on_path:  # each knot's arc length is where the curve passes its waypoint
        at = body.curve.derivs(body.curve.param_at_arc(m.s_m), 0)[0]
        assert math.dist(at, m.pos_ned_m) < 0.02, (m.seq, at, m.pos_ned_m)
