"""The mission runner: flies an already-planned mission (``guidance.mission.MissionPlan``).

A plain object owning the uploaded items, the current item (MISSION_CURRENT), the mission
state and the plan being flown with its mission time. The plan comes from
``guidance.mission.plan_mission`` (the one mission executor); the runner only samples it,
reports progress and says when the plan hands the vehicle back to the commander (``Outcome``).

Item semantics follow ``mission.mavlink_items`` (PX4: seq 0 is flown). The planned mission
reports an item as reached at its planned time, except the last one, which is reached (and
the mission finished) only when the vehicle is within NAV_ACC_RAD of the end, or after a
timeout. While a path piece settles at its end point (``MissionPlan.gate``), mission time
stops until the vehicle is there (at most 20 s), so the next piece starts from where the
vehicle really is.
"""

from __future__ import annotations

import dataclasses
import enum
import math
from collections.abc import Sequence

from mission.mavlink_items import MissionItem
from mission.reference import FlatReference, Vec3
from quadsitl.commander.state import Event, ItemReached, MissionState, Severity, StatusText
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.guidance.mission import MissionPlan
from quadsitl.params import ParamTable

_GATE_MAX_S = 20.0  # longest wait at a path's end for a lagging vehicle
_END_TIMEOUT_S = 10.0  # a mission whose end is never reached finishes this long after its time


class Outcome(enum.Enum):
    FLYING = "flying"  # the plan flies the vehicle
    LAND_NOW = "land_now"  # the plan ended above its landing point: the commander lands from there
    LANDED = "landed"  # the plan's descent touched down: the mission is finished


class MissionRunner:
    def __init__(self, params: ParamTable, events: list[Event]) -> None:
        self.params = params
        self._events = events  # the commander's outbox (shared)
        self.items: tuple[MissionItem, ...] = ()
        self.seq = 0
        self.state = MissionState.NO_MISSION
        self.plan: MissionPlan | None = None  # being flown
        self._t0_us = 0
        self._off = 0
        self._last_s = -1.0
        self._final_pending = False
        self._prev_us: int | None = None
        self._gate_held_s = 0.0
        self.land_from: tuple[Vec3, float] = ((0.0, 0.0, 0.0), 0.0)  # where a LAND_NOW hands over

    # ---------------------------------------------------------------- the mission
    def set_items(self, items: Sequence[MissionItem]) -> None:
        self.items = tuple(items)
        self.seq = 0
        self.state = MissionState.NOT_STARTED if items else MissionState.NO_MISSION

    def remaining(self) -> tuple[int, list[MissionItem]]:
        """(offset, items from ``seq`` renumbered from 0): what the planner is given."""
        off = self.seq
        return off, [dataclasses.replace(it, seq=it.seq - off) for it in self.items[off:]]

    @property
    def flying(self) -> bool:
        return self.plan is not None

    def start(self, plan: MissionPlan, offset: int, t_us: int) -> None:
        """Fly ``plan`` (planned from item ``offset``) from ``t_us``."""
        self.plan = plan
        self._final_pending = False
        self._t0_us = t_us
        self._off = offset
        self._last_s = -1.0
        self._prev_us = None
        self._gate_held_s = 0.0

    def stop(self) -> None:
        self.plan = None

    def pause(self) -> None:
        self.plan = None
        if self.state is MissionState.ACTIVE:
            self.state = MissionState.PAUSED

    # ---------------------------------------------------------------- the setpoint
    def setpoint(self, t_us: int) -> tuple[str, object]:
        return self.plan.setpoint((t_us - self._t0_us) * 1e-6, mission_start_s=self._t0_us * 1e-6)

    def reference(self, t_us: int, est: StateEstimate | None) -> FlatReference:
        """The flat reference now; on a path piece, the vehicle's own state."""
        _, ref = self.setpoint(t_us)
        if isinstance(ref, FlatReference):
            return ref
        pos = est.pos_ned_m if est is not None else (0.0, 0.0, 0.0)
        return FlatReference(pos_ned_m=pos, yaw_rad=est.yaw_rad if est is not None else 0.0)

    # ---------------------------------------------------------------- progress
    def update(self, t_us: int, est: StateEstimate, *, on_ground: bool, flying: bool) -> Outcome:
        plan = self.plan
        t_s = (t_us - self._t0_us) * 1e-6
        gate = plan.gate(t_s)
        if gate is not None and self._prev_us is not None:
            # A path piece settling at its end: stop mission time until the vehicle is there
            # (TFL may lag the nominal arc length), for at most _GATE_MAX_S per gate.
            point, _left = gate
            if math.dist(est.pos_ned_m, point) > self.params.get("NAV_ACC_RAD") and self._gate_held_s < _GATE_MAX_S:
                dt_us = t_us - self._prev_us
                self._t0_us += dt_us
                self._gate_held_s += dt_us * 1e-6
                t_s = (t_us - self._t0_us) * 1e-6
        elif gate is None:
            self._gate_held_s = 0.0
        self._prev_us = t_us
        off = self._off
        last_seq = len(self.items) - 1
        for seq in plan.reached_between(self._last_s, t_s):
            if seq + off == last_seq and not plan.lands:
                self._final_pending = True  # announced when the vehicle is really there
                continue
            self._events.append(ItemReached(seq + off))
        self._last_s = max(self._last_s, t_s)
        if self.items:
            self.seq = min(off + plan.current_seq(t_s), last_seq)
        if t_s >= plan.duration_s and self.state is MissionState.ACTIVE and not plan.lands:
            # The plan's time is up; the mission is finished when the vehicle has arrived
            # (within NAV_ACC_RAD of the end), or after a timeout for a vehicle that cannot.
            err = math.dist(est.pos_ned_m, plan.end_pos_ned_m)
            if err <= self.params.get("NAV_ACC_RAD") or t_s >= plan.duration_s + _END_TIMEOUT_S:
                if self._final_pending:
                    self._events.append(ItemReached(last_seq))
                    self._final_pending = False
                self.state = MissionState.COMPLETE
                self._say(Severity.INFO, "Mission finished" if err <= self.params.get("NAV_ACC_RAD")
                          else f"Mission finished {err:.1f} m from its end")
        if plan.lands and t_s >= plan.duration_s and flying and self.state is MissionState.ACTIVE:
            # the plan ends above its landing point: land from there like every landing
            # (Land step: QS_CTRL_GND's controller, touchdown detection, disarm)
            self.plan = None
            self.land_from = (plan.end_pos_ned_m, plan.end_yaw_rad)
            return Outcome.LAND_NOW
        if plan.lands and flying and self.reference(t_us, est).pos_ned_m[2] > -0.5:
            # the plan's reference is at the ground: touchdown ends the mission
            v = est.vel_ned_m_s
            if on_ground and abs(v[2]) < 0.5 and math.hypot(v[0], v[1]) < 0.5:
                for seq, t_reach in plan.reached:  # what the early touchdown skipped
                    if t_reach > t_s:
                        self._events.append(ItemReached(seq + off))
                self.seq = last_seq
                self._last_s = math.inf  # everything is announced
                self.state = MissionState.COMPLETE
                self._say(Severity.INFO, "Landing detected: mission finished")
                return Outcome.LANDED
        return Outcome.FLYING

    def _say(self, severity: Severity, text: str) -> None:
        self._events.append(StatusText(severity, text))
