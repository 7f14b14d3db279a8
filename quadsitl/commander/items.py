"""Mission execution for the commander: the planned mission (``guidance.plan_mission``) and,
without a vehicle model, item by item with the commander's own moves.

A mixin of ``Commander``. Item semantics follow ``mission.mavlink_items`` (PX4: seq 0 is
flown). The planned mission reports an item as reached at its planned time, except the last
one, which is reached (and the mission finished) only when the vehicle is within
NAV_ACC_RAD of the end, or after a timeout. While a path piece settles at its end point
(``MissionPlan.gate``), mission time stops until the vehicle is there (at most 20 s), so
the next piece starts from where the vehicle really is.
"""

from __future__ import annotations

import dataclasses
import math
from typing import TYPE_CHECKING

from mission.flat_reference import Vec3
from mission.geo import ned_from_geodetic
from mission.mavlink_items import CONTROLLERS, RELATIVE_ALT_FRAMES, Cmd, Frame, MissionItem
from quadsitl.commander.motion import Hold
from quadsitl.commander.state import ItemReached, MissionState, Mode, Severity
from quadsitl.commander.steps import _ACCEPT_TIMEOUT_S, Goto, Land, MissionDone, Reached, Step, Wait
from quadsitl.estimation.estimate import StateEstimate

if TYPE_CHECKING:
    from quadsitl.guidance.mission import MissionPlan

_GATE_MAX_S = 20.0  # longest wait at a path's end for a lagging vehicle


class ItemsMixin:
    # the Commander's attributes this mixin sets (see commander.py)
    _mplan: MissionPlan | None
    _mplan_prev_us: int | None
    _landed_t_us: int | None
    controller_override: str | None

    def _start_plan(self, t_us: int) -> None:
        from quadsitl.guidance.mission import (
            MissionParams,
            PlanError,
            limits_from_model,
            plan_mission,
        )

        off = self.mission_seq
        items = [dataclasses.replace(it, seq=it.seq - off) for it in self.mission[off:]]
        pos, yaw = self._ref_end()
        try:
            plan = plan_mission(
                items, home=self.home, limits=limits_from_model(self.model),
                params=MissionParams.from_params(self.params.get), start_pos_ned_m=pos, start_yaw_rad=yaw,
            )
        except (PlanError, ValueError) as exc:
            self.say(Severity.CRITICAL, f"Mission not flyable: {exc}")
            self._enter(Mode.HOLD, t_us)
            return
        except Exception as exc:  # noqa: BLE001 - a planner bug must not take the vehicle down
            self.say(Severity.CRITICAL, f"Mission planner failed ({type(exc).__name__}: {exc}); holding")
            self._enter(Mode.HOLD, t_us)
            return
        for line in plan.statustexts:
            self.say(Severity.NOTICE, line)
        self._mplan = plan
        self._final_pending = False
        self._mplan_t0_us = t_us
        self._mplan_off = off
        self._mplan_last_s = -1.0
        self._mplan_prev_us = None
        self._gate_held_s = 0.0

    def _sequence_plan(self, t_us: int, est: StateEstimate) -> None:
        plan = self._mplan
        assert plan is not None  # called while a plan flies
        t_s = (t_us - self._mplan_t0_us) * 1e-6
        gate = plan.gate(t_s)
        if gate is not None and self._mplan_prev_us is not None:
            # A path piece settling at its end: stop mission time until the vehicle is there
            # (TFL may lag the nominal arc length), for at most _GATE_MAX_S per gate.
            point, _left = gate
            if math.dist(est.pos_ned_m, point) > self.params.get("NAV_ACC_RAD") and self._gate_held_s < _GATE_MAX_S:
                dt_us = t_us - self._mplan_prev_us
                self._mplan_t0_us += dt_us
                self._gate_held_s += dt_us * 1e-6
                t_s = (t_us - self._mplan_t0_us) * 1e-6
        elif gate is None:
            self._gate_held_s = 0.0
        self._mplan_prev_us = t_us
        off = self._mplan_off
        last_seq = len(self.mission) - 1
        for seq in plan.reached_between(self._mplan_last_s, t_s):
            if seq + off == last_seq and not plan.lands:
                self._final_pending = True  # announced when the vehicle is really there
                continue
            self._events.append(ItemReached(seq + off))
        self._mplan_last_s = max(self._mplan_last_s, t_s)
        if self.mission:
            self.mission_seq = min(off + plan.current_seq(t_s), last_seq)
        if t_s >= plan.duration_s and self.mission_state is MissionState.ACTIVE and not plan.lands:
            # The plan's time is up; the mission is finished when the vehicle has arrived
            # (within NAV_ACC_RAD of the end), or after a timeout for a vehicle that cannot.
            err = math.dist(est.pos_ned_m, plan.end_pos_ned_m)
            if err <= self.params.get("NAV_ACC_RAD") or t_s >= plan.duration_s + _ACCEPT_TIMEOUT_S:
                if self._final_pending:
                    self._events.append(ItemReached(last_seq))
                    self._final_pending = False
                self.mission_state = MissionState.COMPLETE
                self.say(Severity.INFO, "Mission finished" if err <= self.params.get("NAV_ACC_RAD")
                         else f"Mission finished {err:.1f} m from its end")
        if plan.lands and t_s >= plan.duration_s and self.flying and self.mission_state is MissionState.ACTIVE:
            # the plan ends above its landing point: land from there like every landing
            # (Land step: QS_CTRL_GND's controller, touchdown detection, disarm)
            self._mplan = None
            self._set_traj(Hold(plan.end_pos_ned_m, plan.end_yaw_rad), t_us)
            self._plan(t_us, [Land()])
            return
        if plan.lands and self.flying and self.reference(t_us).pos_ned_m[2] > -0.5:
            # the plan's reference is at the ground: touchdown ends the mission
            v = est.vel_ned_m_s
            if self.on_ground and abs(v[2]) < 0.5 and math.hypot(v[0], v[1]) < 0.5:
                for seq, t_reach in plan.reached:  # what the early touchdown skipped
                    if t_reach > t_s:
                        self._events.append(ItemReached(seq + off))
                self.mission_seq = last_seq
                self._mplan_last_s = math.inf  # everything is announced
                self.flying = False
                self._landed_t_us = t_us
                self.mission_state = MissionState.COMPLETE
                self.say(Severity.INFO, "Landing detected: mission finished")

    def _expand_item(self, t_us: int) -> list[Step] | None:
        """Steps for mission item ``mission_seq``; None when the mission is over."""
        if self.mission_seq >= len(self.mission) or self.mission_state is not MissionState.ACTIVE:
            return None
        seq = self.mission_seq
        item = self.mission[seq]
        steps: list[Step] = []
        cmd = item.command
        acc = item.param2 if cmd == Cmd.NAV_WAYPOINT and item.param2 else self.params.get("NAV_ACC_RAD")
        yaw = None if item.param4 is None or cmd not in (Cmd.NAV_WAYPOINT, Cmd.NAV_TAKEOFF) else math.radians(item.param4)
        if cmd in (Cmd.NAV_WAYPOINT, Cmd.NAV_SPLINE_WAYPOINT, Cmd.NAV_LOITER_TIME, Cmd.USER_1_PATH_CIRCLE):
            steps.append(Goto(self._item_ned(item), yaw, None, acc))
            hold = item.param1 or 0.0
            if hold > 0:
                steps.append(Wait(hold))
            if cmd == Cmd.USER_1_PATH_CIRCLE:
                self.say(Severity.WARNING, f"item {seq}: path circle flown as its centre (no path guidance)")
        elif cmd == Cmd.NAV_TAKEOFF:
            (x, y, _), _ = self._ref_end()
            target = self._item_ned(item)
            steps.append(Goto((x, y, target[2]), yaw, None, 0.5, takeoff=True))
        elif cmd == Cmd.NAV_LAND:
            if item.has_position:
                (_, _, z), _ = self._ref_end()
                t = self._item_ned(item)
                steps.append(Goto((t[0], t[1], z), None, None, acc))
            steps.append(Reached(seq))
            steps.append(Land())
            self.mission_seq = seq
            return steps
        elif cmd == Cmd.NAV_RETURN_TO_LAUNCH:
            steps += self._rtl_steps()
            steps.insert(0, Reached(seq))
            return steps
        elif cmd == Cmd.NAV_DELAY:
            steps.append(Wait(item.param1 or 0.0))
        elif cmd == Cmd.CONDITION_YAW:
            pos, yaw0 = self._ref_end()
            target_yaw = math.radians(item.param1 or 0.0) + (yaw0 if item.param4 == 1.0 else 0.0)
            steps.append(Goto(pos, target_yaw, None, 10.0))
        elif cmd == Cmd.DO_CHANGE_SPEED:
            if item.param2 is not None and item.param2 > 0 and item.param1 in (None, 0.0, 1.0):
                self.speed_override_m_s = item.param2
        elif cmd == Cmd.USER_4_CONTROLLER:
            self.controller_override = CONTROLLERS[int(item.param1 or 0)]
        steps.append(Reached(seq))
        if seq == len(self.mission) - 1:
            steps.append(MissionDone())
        return steps

    def _item_ned(self, item: MissionItem) -> Vec3:
        if item.frame == Frame.LOCAL_NED:
            return item.local_ned_m
        cur, _ = self._ref_end()
        z = item.z if item.z is not None else -cur[2]
        alt_amsl = z + self.home.alt_amsl_m if item.frame in RELATIVE_ALT_FRAMES else z
        if not item.has_position:
            return (cur[0], cur[1], -(alt_amsl - self.home.alt_amsl_m))
        n, e, d = ned_from_geodetic(item.lat_deg, item.lon_deg, alt_amsl, self.home)
        return (n, e, d)
