"""Commander logic with a perfectly tracking vehicle: the estimate is the reference itself.

Oracles: the transition table, the arming checks, failsafe timers in (scaled) simulated
time, the analytic limits of the smooth moves, the offboard filter's second-order response.
"""

from __future__ import annotations

import math

import pytest

from firmware_sim.bus import SensorId, SensorStatus
from firmware_sim.profile import load_vehicle_profile
from mission.geo import GeoPoint
from quadsitl.commander.commander import Commander
from quadsitl.commander.motion import S_ACC_PEAK, S_VEL_PEAK, Descend, Limits, Move
from quadsitl.commander.offboard import OffboardFilter, OffboardTarget
from quadsitl.commander.state import TRANSITIONS, LandedState, MissionState, Mode, Need, Result, check_transition
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.params import ParamTable
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile

HOME = GeoPoint(lat_deg=47.0, lon_deg=8.0, alt_amsl_m=400.0)
ALL = frozenset(SensorId)
MODEL = vehicle_model_from_profile(load_vehicle_profile("iris"))
DT_US = 20_000


def est_at(t_us, pos, vel=(0.0, 0.0, 0.0), yaw=0.0, valid=True) -> StateEstimate:
    return StateEstimate(t_us=t_us, pos_ned_m=pos, vel_ned_m_s=vel, q_ned_frd=(1.0, 0.0, 0.0, 0.0),
                         rate_frd_rad_s=(0.0, 0.0, 0.0), yaw_rad=yaw, pos_meas_ned_m=pos, pos_meas_t_us=t_us,
                         heading_meas_rad=yaw, attitude_valid=valid, position_valid=valid)


class Perfect:
    """Steps the commander at 50 Hz; the vehicle is exactly where the reference says."""

    def __init__(self, c: Commander | None = None) -> None:
        self.params = ParamTable() if c is None else c.params
        self.c = c or Commander(self.params, HOME, model=MODEL)
        self.t = 0
        self.pos = (0.0, 0.0, 0.0)
        self.c.update(0, est_at(0, self.pos), True, SensorStatus(present=ALL, healthy=ALL), 0.0)

    def run(self, seconds: float, heartbeat_every_s: float | None = None) -> None:
        end = self.t + int(seconds * 1e6)
        next_hb = self.t
        while self.t < end:
            self.t += DT_US
            sp = self.c.setpoint(self.t, est_at(self.t, self.pos))
            if sp.armed:
                p = sp.ref.pos_ned_m
                self.pos = (p[0], p[1], min(p[2], 0.0))
                vel = sp.ref.vel_ned_m_s
            else:
                vel = (0.0, 0.0, 0.0)
            if heartbeat_every_s is not None and self.t >= next_hb:
                self.c.on_gcs_heartbeat(self.t)
                next_hb = self.t + int(heartbeat_every_s * 1e6)
            on_ground = self.pos[2] >= -1e-3
            self.c.update(self.t, est_at(self.t, self.pos, vel if not on_ground else (0.0, 0.0, 0.0)), on_ground,
                          SensorStatus(present=ALL, healthy=ALL), 15.0 if sp.armed else 0.0)

    def texts(self) -> list[str]:
        return [getattr(e, "text", "") for e in self.c.drain_events()]


def test_transition_table_reasons():
    assert check_transition(Mode.HOLD, frozenset()) is None
    reason = check_transition(Mode.MISSION, frozenset({Need.POSITION}))
    assert reason is not None and "mission" in reason
    assert check_transition(Mode.OFFBOARD, frozenset({Need.POSITION})) is not None
    assert set(TRANSITIONS) == set(Mode)


def test_arming_checks_refuse_with_reason():
    v = Perfect()
    c = v.c
    c.update(v.t, est_at(v.t, (0.0, 0.0, 0.0), valid=False), True, SensorStatus(present=ALL, healthy=ALL), 0.0)
    r = c.arm(v.t)
    assert r.result is Result.DENIED and "attitude" in r.reason
    c.update(v.t, est_at(v.t, (0.0, 0.0, 0.0)), True, SensorStatus(present=ALL, healthy=ALL - {SensorId.BARO}), 0.0)
    assert "baro" in c.arm(v.t).reason
    c.update(v.t, est_at(v.t, (0.0, 0.0, 0.0)), True, SensorStatus(present=ALL, healthy=ALL), 0.0)
    assert c.set_mode(Mode.LAND, v.t).result is Result.TEMPORARILY_REJECTED  # landed, disarmed
    assert c.arm(v.t).ok and c.armed


def test_takeoff_climbs_to_param_altitude_then_holds_and_land_disarms():
    v = Perfect()
    v.params.set("MIS_TAKEOFF_ALT", 4.0)
    c = v.c
    assert c.arm(v.t).ok and c.takeoff(v.t).ok
    assert c.landed_state is LandedState.TAKEOFF
    v.run(8.0)
    assert v.pos[2] == pytest.approx(-4.0, abs=1e-6)
    assert c.mode is Mode.HOLD and c.landed_state is LandedState.IN_AIR
    assert c.land(v.t).ok
    v.run(15.0)
    assert not c.armed and c.landed_state is LandedState.ON_GROUND
    assert any("Disarmed" in t for t in v.texts())


def test_gcs_link_loss_timer_is_scaled_by_speed():
    v = Perfect()
    c = v.c
    c.time_scale = 10.0  # --speed 10: peers' 1 Hz heartbeats arrive every 10 s simulated
    assert c.arm(v.t).ok and c.takeoff(v.t).ok
    v.run(60.0, heartbeat_every_s=10.0)
    assert c.mode is Mode.HOLD  # a 10 s gap is not a loss at 10x
    v.texts()
    c.on_gcs_heartbeat(v.t)  # the last one
    v.run(99.0)  # silence: 99 s simulated < COM_DL_LOSS_T(10 s) × 10
    assert c.mode is Mode.HOLD
    v.run(3.0)
    assert c.mode is Mode.RTL
    assert any("Data link lost" in t for t in v.texts())


def test_offboard_needs_stream_and_falls_back_to_hold_when_it_stops():
    v = Perfect()
    c = v.c
    assert c.arm(v.t).ok and c.takeoff(v.t).ok
    v.run(6.0)
    assert c.set_mode(Mode.OFFBOARD, v.t).result is Result.DENIED
    target = OffboardTarget(pos_ned_m=(3.0, 0.0, -2.5), yaw_rad=0.0)
    c.on_offboard_target(v.t, target)
    assert c.set_mode(Mode.OFFBOARD, v.t).ok
    for _ in range(100):  # stream at 10 Hz for 10 s
        c.on_offboard_target(v.t, target)
        v.run(0.1)
    assert math.dist(v.pos, (3.0, 0.0, -2.5)) < 0.05
    assert c.mode is Mode.OFFBOARD
    v.run(1.5)  # COM_OF_LOSS_T = 1 s
    assert c.mode is Mode.HOLD
    assert math.dist(c.reference(v.t).pos_ned_m, (3.0, 0.0, -2.5)) < 0.05  # holds where it was
    assert any("Offboard" in t for t in v.texts())


def test_geofence_breach_holds():
    v = Perfect()
    c = v.c
    v.params.set("GF_MAX_HOR_DIST", 10.0)
    assert c.arm(v.t).ok and c.takeoff(v.t).ok
    v.run(6.0)
    assert c.reposition(v.t, (30.0, 0.0, -2.5), None, None).ok
    v.run(20.0)
    assert any("Geofence" in t for t in v.texts())
    assert math.hypot(v.pos[0], v.pos[1]) < 15.0  # stopped soon after the breach


def test_mission_flies_items_and_reports_progress():
    from mission.geo import geodetic_from_ned
    from mission.mavlink_items import item_from_wire

    v = Perfect()
    c = v.c
    items = []
    for i, (n, e) in enumerate([(5.0, 0.0), (5.0, 5.0)]):
        lat, lon, _ = geodetic_from_ned((n, e, 0.0), HOME)
        items.append(item_from_wire(seq=i, frame=6, command=16, param1=0.0, param2=0.5, param3=0.0, param4=math.nan,
                                    x=round(lat * 1e7), y=round(lon * 1e7), z=5.0, int_encoded=True))
    c.set_mission(items, v.t)
    assert c.mission_state is MissionState.NOT_STARTED
    assert c.arm(v.t).ok and c.start_mission(v.t).ok
    v.run(30.0)
    ev = c.drain_events()
    reached = [e.seq for e in ev if hasattr(e, "seq")]
    assert reached == [0, 1]
    assert c.mission_state is MissionState.COMPLETE
    assert math.dist(v.pos, (5.0, 5.0, -5.0)) < 0.02


def test_move_respects_limits_and_is_c4_at_the_ends():
    lim = Limits(speed_h_m_s=4.0, speed_up_m_s=2.0, speed_down_m_s=1.0, acc_h_m_s2=3.0, acc_v_m_s2=2.0, yaw_rate_rad_s=1.0)
    m = Move((0.0, 0.0, 0.0), (30.0, 40.0, -5.0), 0.0, 1.0, lim)
    T = m.duration_s
    assert T == pytest.approx(max(S_VEL_PEAK * 50.0 / 4.0, math.sqrt(S_ACC_PEAK * 50.0 / 3.0)))
    for end in (0.0, T):
        r = m.sample(end)
        for vec in (r.vel_ned_m_s, r.acc_ned_m_s2, r.jerk_ned_m_s3, r.snap_ned_m_s4):
            assert max(abs(x) for x in vec) < 1e-9
    assert m.sample(T).pos_ned_m == pytest.approx((30.0, 40.0, -5.0))
    speeds = [math.hypot(*m.sample(T * k / 400).vel_ned_m_s[:2]) for k in range(401)]
    assert max(speeds) <= 4.0 + 1e-6 and max(speeds) > 3.95
    # velocity is the derivative of position (finite difference)
    h = 1e-4
    a, b = m.sample(T / 3), m.sample(T / 3 + h)
    assert (b.pos_ned_m[0] - a.pos_ned_m[0]) / h == pytest.approx(a.vel_ned_m_s[0], rel=1e-3)
    # at rest outside [0, T]: the end points, and continuous with the inside
    assert m.sample(T + 7.0) is m.sample(T) and m.sample(-1.0) is m.sample(0.0)
    assert m.sample(-1.0).pos_ned_m == (0.0, 0.0, 0.0) and m.sample(T + 7.0).yaw_rad == pytest.approx(1.0)
    near = m.sample(T * (1 - 1e-9))
    assert near.pos_ned_m == pytest.approx(m.sample(T).pos_ned_m, abs=1e-9)
    assert near.yaw_rad == pytest.approx(m.sample(T).yaw_rad, abs=1e-9)


def test_descend_reaches_steady_sink_rate_continuously():
    d = Descend((0.0, 0.0, -10.0), 0.0, 0.7, 2.0)
    assert d.sample(0.0).vel_ned_m_s[2] == 0.0
    assert d.sample(d.ramp_s).vel_ned_m_s[2] == pytest.approx(0.7)
    assert d.sample(d.ramp_s).pos_ned_m[2] == pytest.approx(-10.0 + 0.7 * d.ramp_s / 2)
    assert d.sample(d.ramp_s + 5.0).pos_ned_m[2] == pytest.approx(-10.0 + 0.7 * (d.ramp_s / 2 + 5.0))


def test_offboard_filter_is_critically_damped_second_order():
    tau = 0.5
    f = OffboardFilter((0.0, 0.0, 0.0), 0.0, tau, 100.0, 100.0)
    f.target = OffboardTarget(pos_ned_m=(1.0, 0.0, 0.0))
    t = 0
    f.step(t)
    while t < 1_000_000:  # 1 s = 2 τ
        t += 1000
        r = f.step(t)
    # x(t) = 1 − (1 + t/τ) e^{−t/τ}
    assert r.pos_ned_m[0] == pytest.approx(1.0 - 3.0 * math.exp(-2.0), abs=3e-3)
    f.target = OffboardTarget(vel_ned_m_s=(0.0, 2.0, 0.0))
    for _ in range(5000):
        t += 1000
        r = f.step(t)
    assert r.vel_ned_m_s[1] == pytest.approx(2.0, abs=1e-3)


def test_planned_mission_takeoff_waypoints_rtl_reports_every_item_and_disarms():
    from firmware_sim.profile import load_vehicle_profile
    from mission.geo import geodetic_from_ned
    from mission.mavlink_items import item_from_wire
    from quadsitl.runtime.vehicle_model import vehicle_model_from_profile

    model = vehicle_model_from_profile(load_vehicle_profile("iris"))
    params = ParamTable()
    params.set("RTL_RETURN_ALT", 8.0)
    v = Perfect(Commander(params, HOME, model=model))
    c = v.c

    def wp(seq, n, e):
        lat, lon, _ = geodetic_from_ned((n, e, 0.0), HOME)
        return item_from_wire(seq=seq, frame=6, command=16, param1=1.0, param2=1.0, param3=0.0, param4=math.nan,
                              x=round(lat * 1e7), y=round(lon * 1e7), z=6.0, int_encoded=True)

    takeoff = item_from_wire(seq=0, frame=6, command=22, param1=0.0, param2=0.0, param3=0.0, param4=math.nan,
                             x=0, y=0, z=6.0, int_encoded=True)
    rtl = item_from_wire(seq=3, frame=2, command=20, param1=0.0, param2=0.0, param3=0.0, param4=0.0,
                         x=0, y=0, z=0.0, int_encoded=True)
    c.set_mission([takeoff, wp(1, 10.0, 0.0), wp(2, 10.0, 10.0), rtl], v.t)
    assert c.arm(v.t).ok and c.start_mission(v.t).ok
    best = [math.inf, math.inf]
    reached = []
    for _ in range(600):
        v.run(0.5)
        best[0] = min(best[0], math.dist(v.pos, (10.0, 0.0, -6.0)))
        best[1] = min(best[1], math.dist(v.pos, (10.0, 10.0, -6.0)))
        reached += [e.seq for e in c.drain_events() if hasattr(e, "seq")]
        if not c.armed:
            break
    assert reached == [0, 1, 2, 3]
    assert max(best) < 0.05  # waypoints with a hold are passed through exactly
    assert c.mission_state is MissionState.COMPLETE and not c.armed
    assert math.hypot(v.pos[0], v.pos[1]) < 0.5 and abs(v.pos[2]) < 0.01  # landed at home


def test_battery_drains_with_thrust_and_warns_below_threshold():
    v = Perfect()
    v.params.set("BAT1_CAPACITY", 100.0)  # a tiny pack, applied while running
    c = v.c
    assert c.arm(v.t).ok and c.takeoff(v.t).ok
    soc0 = c.battery.soc
    v.run(60.0)
    # 15 N of thrust ≈ 1.53 kg·g → 15 W/kg·1.53 + 2 W ≈ 25 W; at ≈16 V ≈ 1.5 A → 25 mAh/min
    used = c.battery.consumed_mah
    assert 15.0 < used < 40.0, used
    assert c.battery.soc < soc0
    v.run(240.0)  # down to ≈ 0 % : the warning at BAT_LOW_THR (15 %) has been given
    assert any("Battery low" in t for t in v.texts())


def test_hold_while_moving_brakes_smoothly_to_rest():
    v = Perfect()
    c = v.c
    assert c.arm(v.t).ok and c.takeoff(v.t).ok
    v.run(6.0)
    assert c.reposition(v.t, (60.0, 0.0, -2.5), None, None).ok
    v.run(14.0)  # mid-move (the 60 m move takes ≈ 30 s), near cruise speed
    before = c.reference(v.t)
    assert before.vel_ned_m_s[0] > 3.0
    assert c.set_mode(Mode.HOLD, v.t).ok
    after = c.reference(v.t)
    assert after.vel_ned_m_s == pytest.approx(before.vel_ned_m_s, abs=1e-6)  # no velocity step
    assert after.pos_ned_m == pytest.approx(before.pos_ned_m, abs=1e-6)
    peak_dec = 0.0
    prev = after.vel_ned_m_s[0]
    for _ in range(300):
        v.run(0.02)
        vel = c.reference(v.t).vel_ned_m_s[0]
        peak_dec = max(peak_dec, (prev - vel) / 0.02)
        prev = vel
    assert prev == pytest.approx(0.0, abs=1e-9)
    assert peak_dec <= 2.0 * v.params.get("MPC_ACC_HOR") * 1.05
    x_stop = c.reference(v.t).pos_ned_m[0]
    v.run(5.0)
    assert c.reference(v.t).pos_ned_m[0] == pytest.approx(x_stop)  # and holds there


@pytest.mark.parametrize("ctrl, gnd, climb, hold", [
    (3, 3, "gpi", "gpi"),  # the defaults: the paper controllers
    (0, 0, "pid", "pid"),  # the baseline throughout
    (0, 3, "gpi", "pid"),  # GPI near the ground only
    (2, 0, "pid", "gpi"),  # tfl: the commander's own moves are trajectories, flown by GPI
    (1, 1, "gpi", "gpi"),
])
def test_the_commanders_moves_fly_with_the_chosen_trajectory_controller(ctrl, gnd, climb, hold):
    v = Perfect()
    v.params.set("QS_CTRL", ctrl)
    v.params.set("QS_CTRL_GND", gnd)
    v.run(0.5)
    assert v.c.arm(v.t).ok and v.c.takeoff(v.t, 3.0).ok
    v.run(0.5)
    assert v.c.setpoint(v.t, est_at(v.t, v.pos)).controller == climb
    v.run(10.0)
    assert v.c.mode is Mode.HOLD and v.pos[2] == pytest.approx(-3.0, abs=0.05)
    assert v.c.setpoint(v.t, est_at(v.t, v.pos)).controller == hold


def test_a_mission_without_a_move_finishes_where_the_vehicle_is():
    from mission.mavlink_items import Cmd, Frame, MissionItem

    v = Perfect()
    c = v.c
    c.set_mission([MissionItem(seq=0, frame=Frame.MISSION, command=Cmd.DO_CHANGE_SPEED, param1=1.0, param2=3.0)], v.t)
    assert c.arm(v.t).ok and c.start_mission(v.t).ok
    v.run(10.0)
    events = c.drain_events()
    assert [e.seq for e in events if hasattr(e, "seq")] == [0]
    assert c.mission_state is MissionState.COMPLETE
    assert not any("fault" in getattr(e, "text", "") for e in events)


def test_a_governed_reference_is_the_chain_rule_of_the_slowed_trajectory():
    from quadsitl.commander.mission_runner import time_scaled

    lim = Limits(speed_h_m_s=4.0, speed_up_m_s=2.0, speed_down_m_s=1.0, acc_h_m_s2=3.0, acc_v_m_s2=2.0, yaw_rate_rad_s=1.0)
    m = Move((0.0, 0.0, 0.0), (30.0, 40.0, -5.0), 0.0, 1.0, lim)
    tau0, r0, r_dot, h = m.duration_s / 3, 0.6, -0.4, 1e-4

    def pos(t):  # the trajectory flown at τ(t) = τ0 + r0 t + ½ ṙ t²
        return m.sample(tau0 + r0 * t + 0.5 * r_dot * t * t).pos_ned_m

    def vel(t):
        return time_scaled(m.sample(tau0 + r0 * t + 0.5 * r_dot * t * t), r0 + r_dot * t, r_dot).vel_ned_m_s

    ref = time_scaled(m.sample(tau0), r0, r_dot)
    for k in range(3):
        assert (pos(h)[k] - pos(-h)[k]) / (2 * h) == pytest.approx(ref.vel_ned_m_s[k], rel=1e-5, abs=1e-9)
        assert (vel(h)[k] - vel(-h)[k]) / (2 * h) == pytest.approx(ref.acc_ned_m_s2[k], rel=1e-4, abs=1e-7)


def test_a_vehicle_that_stops_moving_stops_the_mission_and_is_told_why():
    from mission.geo import geodetic_from_ned
    from mission.mavlink_items import item_from_wire

    v = Perfect()
    c = v.c
    lat, lon, _ = geodetic_from_ned((30.0, 0.0, 0.0), HOME)
    c.set_mission([item_from_wire(seq=0, frame=6, command=16, param1=0.0, param2=1.0, param3=0.0, param4=math.nan,
                                  x=round(lat * 1e7), y=round(lon * 1e7), z=5.0, int_encoded=True)], v.t)
    assert c.arm(v.t).ok and c.start_mission(v.t).ok
    while not c.runner.flying:  # the climb to MIS_TAKEOFF_ALT, then the plan
        v.run(0.1)
    v.run(4.0)  # under way north
    stuck = v.pos
    texts = []
    for _ in range(500):  # 10 s with the vehicle held where it is (as by a wind it cannot beat)
        v.t += DT_US
        c.setpoint(v.t, est_at(v.t, stuck))
        c.update(v.t, est_at(v.t, stuck), False, SensorStatus(present=ALL, healthy=ALL), 15.0)
        texts += [getattr(e, "text", "") for e in c.drain_events()]
    ref = c.reference(v.t)
    # the reference waits, creeping up to twice GOVERNOR_ERR_M from the vehicle and no further
    assert c.runner.rate < 1e-3 and 1.9 < math.dist(ref.pos_ned_m, stuck) <= 2.0 + 1e-9
    assert math.hypot(*ref.vel_ned_m_s) < 1e-3
    assert sum(t.startswith("Mission waits: vehicle") for t in texts) == 1, texts
    v.pos = stuck
    v.run(40.0)  # free again: it catches up and the mission goes on
    assert c.mission_state is MissionState.COMPLETE and math.dist(v.pos, (30.0, 0.0, -5.0)) < 0.05
