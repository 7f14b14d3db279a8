"""The commander's move queue: the steps (turned into smooth motion when each one starts) and
their sequencing — go-to (done within its acceptance radius, or after a timeout), wait,
descend (done at touchdown, see failsafe.py), item reached, mission done, start the plan.

``SequencerMixin`` is a mixin of ``Commander``; land and return are built here too.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

from mission.flat_reference import Vec3
from quadsitl.commander.motion import Brake, Descend, Hold, Move
from quadsitl.commander.state import ItemReached, MissionState, Mode, Severity
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.guidance.settings import LAND_FINAL_ALT_M  # fast descent to here, then MPC_LAND_SPEED

_ACCEPT_TIMEOUT_S = 10.0  # a go-to that never gets within its radius moves on after this

@dataclass(frozen=True, slots=True)
class Goto:
    pos_ned_m: Vec3
    yaw_rad: float | None = None  # None: keep the heading
    speed_m_s: float | None = None  # None: cruise speed (or the climb speed for take-off)
    accept_m: float = 1.0
    takeoff: bool = False


@dataclass(frozen=True, slots=True)
class Wait:
    seconds: float


@dataclass(frozen=True, slots=True)
class Land:
    pass


@dataclass(frozen=True, slots=True)
class Reached:
    seq: int


@dataclass(frozen=True, slots=True)
class MissionDone:
    pass


@dataclass(frozen=True, slots=True)
class StartPlan:
    """Fly the mission from ``mission_seq`` with ``quadsitl.guidance.mission.plan_mission``."""


@dataclass(frozen=True, slots=True)
class Stop:
    """Brake smoothly to rest from the current reference velocity."""


@dataclass(frozen=True, slots=True)
class Then:
    """Steps built when this one starts (from where the vehicle is by then)."""

    build: Callable[[], list]


Step = Goto | Wait | Land | Reached | MissionDone | StartPlan | Stop | Then


class SequencerMixin:
    def _land_steps(self) -> list[Step]:
        (x, y, z), _ = self._ref_end()
        steps: list[Step] = []
        if -z > LAND_FINAL_ALT_M + 1.0 and not self.position_lost:
            steps.append(Goto((x, y, -LAND_FINAL_ALT_M), None, None, 0.5))
        steps.append(Land())
        return steps

    def _rtl_steps(self) -> list[Step]:
        (x, y, z), _ = self._ref_end()
        p = self.params
        alt = max(-z, p.get("RTL_RETURN_ALT"))
        acc = p.get("NAV_ACC_RAD")
        steps: list[Step] = []
        if math.hypot(x, y) > 2.0:
            steps += [Goto((x, y, -alt), None, None, acc), Goto((0.0, 0.0, -alt), None, None, acc)]
        steps += [Goto((0.0, 0.0, -min(alt, p.get("RTL_DESCEND_ALT"))), None, None, acc)]
        steps += [Goto((0.0, 0.0, -LAND_FINAL_ALT_M), None, None, 0.5), Land()]
        return steps

    def _start_next(self, t_us: int) -> None:
        while True:
            if not self._steps:
                if self.mode is Mode.MISSION and self.mission_state is MissionState.ACTIVE:
                    more = self._expand_item(t_us)
                    if more is None:
                        return
                    self._steps = more
                    continue
                self._step = None
                if self.mode is Mode.TAKEOFF:
                    self.mode = Mode.HOLD  # PX4: Takeoff ends in Hold
                    self.say(Severity.INFO, "Takeoff complete: holding")
                return
            step = self._steps.pop(0)
            self._step = step
            self._step_t0_us = t_us
            pos, yaw = self._ref_end()
            if isinstance(step, Goto):
                lim = self._limits(step.speed_m_s, self.params.get("MPC_TKO_SPEED") if step.takeoff else None)
                yaw1 = yaw if step.yaw_rad is None else step.yaw_rad
                self._set_traj(Move(pos, step.pos_ned_m, yaw, yaw1, lim), t_us)
                return
            if isinstance(step, Wait):
                self._set_traj(Hold(pos, yaw), t_us)
                return
            if isinstance(step, Stop):
                ref = self.reference(self._t_us)
                self._set_traj(Brake(ref.pos_ned_m, ref.vel_ned_m_s, ref.yaw_rad, 2.0 * self.params.get("MPC_ACC_HOR")), t_us)
                return
            if isinstance(step, Then):
                self._steps = list(step.build()) + self._steps
                continue
            if isinstance(step, Land):
                self._set_traj(Descend(pos, yaw, self.params.get("MPC_LAND_SPEED"), self.params.get("MPC_ACC_VERT")), t_us)
                return
            if isinstance(step, Reached):
                self._events.append(ItemReached(step.seq))
                if step.seq + 1 < len(self.mission):
                    self.mission_seq = step.seq + 1
                continue
            if isinstance(step, StartPlan):
                self._step = None
                self._start_plan(t_us)
                return
            if isinstance(step, MissionDone):
                self.mission_state = MissionState.COMPLETE
                self.say(Severity.INFO, "Mission finished")
                self._set_traj(Hold(pos, yaw), t_us)
                self._step = None
                return

    def _sequence(self, t_us: int, est: StateEstimate) -> None:
        if self._mplan is not None:
            self._sequence_plan(t_us, est)
            return
        step = self._step
        if step is None:
            if self._steps or (self.mode is Mode.MISSION and self.mission_state is MissionState.ACTIVE and self.armed):
                self._start_next(t_us)
            return
        elapsed = (t_us - self._step_t0_us) * 1e-6
        done = False
        if isinstance(step, Goto):
            dur = self._traj.duration_s
            if elapsed >= dur:
                p, q = est.pos_ned_m, step.pos_ned_m
                if step.takeoff:  # a climb is judged on altitude (GPS drifts sideways)
                    err = abs(p[2] - q[2])
                else:
                    err = math.sqrt((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2)
                done = err <= step.accept_m or elapsed >= dur + _ACCEPT_TIMEOUT_S
        elif isinstance(step, Wait):
            done = elapsed >= step.seconds
        elif isinstance(step, Stop):
            done = elapsed >= self._traj.duration_s
        # Land completes in _check_landing
        if done:
            self._start_next(t_us)
