"""The sequencer of the commander's own moves: take-off climbs, go-tos, brakes, landings, RTL.

A plain object owning the move queue and the trajectory being flown. Every move is planned
from the end of the current reference (``sample``), each step turned into a smooth
``motion`` trajectory when it starts, so a request can re-plan at any time:

- ``Goto``: done within its acceptance radius of the target once the move's time is up (a
  climb is judged on altitude), or ``_ACCEPT_TIMEOUT_S`` later for a vehicle that cannot;
- ``Stop``: brake to rest from the reference's velocity;
- ``Land``: descend at ``MPC_LAND_SPEED`` until the commander detects the touchdown;
- ``Then``: steps built when it starts, from where the reference is by then;
- ``StartPlan``: hand over to the mission runner (the commander starts it).

``update`` tells the commander what happened (``Progress``); the sequencer never changes the
mode itself.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass

from mission.flat_reference import FlatReference, Trajectory, Vec3
from quadsitl.commander.motion import Brake, Descend, Hold, Limits, Move
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.guidance.settings import LAND_FINAL_ALT_M  # fast descent to here, then MPC_LAND_SPEED
from quadsitl.params import ParamTable

_ACCEPT_TIMEOUT_S = 10.0  # a go-to that never gets within its radius moves on after this


@dataclass(frozen=True, slots=True)
class Goto:
    pos_ned_m: Vec3
    yaw_rad: float | None = None  # None: keep the heading
    speed_m_s: float | None = None  # None: cruise speed (or the climb speed for take-off)
    accept_m: float = 1.0
    takeoff: bool = False


@dataclass(frozen=True, slots=True)
class Land:
    pass


@dataclass(frozen=True, slots=True)
class StartPlan:
    """Fly the mission from ``mission_seq`` (the mission runner takes over)."""


@dataclass(frozen=True, slots=True)
class Stop:
    """Brake smoothly to rest from the current reference velocity."""


@dataclass(frozen=True, slots=True)
class Then:
    """Steps built when this one starts (from where the vehicle is by then)."""

    build: Callable[[], list]


Step = Goto | Land | StartPlan | Stop | Then


class Progress(enum.Enum):
    """What ``Sequencer.update`` / ``plan`` report to the commander."""

    BUSY = "busy"  # a step is being flown (or there is nothing to do)
    DONE = "done"  # the last step ended: the queue is empty
    START_PLAN = "start_plan"  # a StartPlan step: start the mission runner now


class _Frozen:
    """The reference at one instant, kept while the next move is planned (Stop brakes from it)."""

    duration_s = 0.0

    def __init__(self, ref: FlatReference) -> None:
        self._ref = ref

    def sample(self, t_s: float) -> FlatReference:
        return self._ref


def limits(params: ParamTable, speed_override_m_s: float | None, speed_h: float | None = None,
           climb: float | None = None) -> Limits:
    """The limits of one move: the step's speed, else DO_CHANGE_SPEED's, else MPC_XY_CRUISE."""
    p = params
    return Limits(
        speed_h_m_s=speed_h or speed_override_m_s or p.get("MPC_XY_CRUISE"),
        speed_up_m_s=climb or p.get("MPC_Z_VEL_MAX_UP"),
        speed_down_m_s=p.get("MPC_Z_VEL_MAX_DN"),
        acc_h_m_s2=p.get("MPC_ACC_HOR"),
        acc_v_m_s2=p.get("MPC_ACC_VERT"),
        yaw_rate_rad_s=math.radians(p.get("MPC_YAWRAUTO_MAX")),
    )


def climb_steps(end: Vec3, alt_m: float) -> list[Step]:
    """A take-off climb straight up to ``alt_m`` above home (judged on altitude)."""
    x, y, _ = end
    return [Goto((x, y, -alt_m), None, None, 0.5, takeoff=True)]


def land_steps(end: Vec3, position_lost: bool) -> list[Step]:
    """Down to LAND_FINAL_ALT_M fast (not without a fix), then the Land descent."""
    x, y, z = end
    steps: list[Step] = []
    if -z > LAND_FINAL_ALT_M + 1.0 and not position_lost:
        steps.append(Goto((x, y, -LAND_FINAL_ALT_M), None, None, 0.5))
    steps.append(Land())
    return steps


def rtl_steps(end: Vec3, params: ParamTable) -> list[Step]:
    """PX4's RTL: up to RTL_RETURN_ALT, home, down to RTL_DESCEND_ALT, then land."""
    x, y, z = end
    p = params
    alt = max(-z, p.get("RTL_RETURN_ALT"))
    acc = p.get("NAV_ACC_RAD")
    steps: list[Step] = []
    if math.hypot(x, y) > 2.0:
        steps += [Goto((x, y, -alt), None, None, acc), Goto((0.0, 0.0, -alt), None, None, acc)]
    steps += [Goto((0.0, 0.0, -min(alt, p.get("RTL_DESCEND_ALT"))), None, None, acc)]
    steps += [Goto((0.0, 0.0, -LAND_FINAL_ALT_M), None, None, 0.5), Land()]
    return steps


class Sequencer:
    """The move queue and the trajectory flown (``sample``), in simulated time."""

    def __init__(self, params: ParamTable) -> None:
        self.params = params
        self.speed_override_m_s: float | None = None  # DO_CHANGE_SPEED from the link
        self.steps: list[Step] = []
        self.step: Step | None = None
        self._step_t0_us = 0
        self.traj: Trajectory = Hold((0.0, 0.0, 0.0), 0.0)
        self._traj_t0_us = 0
        self.now_us = 0  # the commander's last update: new moves start from the reference then

    # ---------------------------------------------------------------- the reference
    def sample(self, t_us: int) -> FlatReference:
        return self.traj.sample((t_us - self._traj_t0_us) * 1e-6)

    def set_traj(self, traj: Trajectory, t_us: int) -> None:
        self.traj = traj
        self._traj_t0_us = t_us

    def hold(self, pos: Vec3, yaw: float, t_us: int) -> None:
        self.set_traj(Hold(pos, yaw), t_us)

    def freeze(self, ref: FlatReference, t_us: int) -> None:
        """Take over another source's reference where it is now (bumpless hand-over)."""
        self.set_traj(_Frozen(ref), t_us)

    # ---------------------------------------------------------------- the queue
    @property
    def landing(self) -> bool:
        return isinstance(self.step, Land)

    @property
    def taking_off(self) -> bool:
        return isinstance(self.step, Goto) and self.step.takeoff

    def clear(self) -> None:
        self.steps.clear()
        self.step = None

    def plan(self, t_us: int, steps: list[Step]) -> Progress:
        self.steps = list(steps)
        self.step = None
        return self._start_next(t_us)

    def _start_next(self, t_us: int) -> Progress:
        while True:
            if not self.steps:
                self.step = None
                return Progress.DONE
            step = self.steps.pop(0)
            self.step = step
            self._step_t0_us = t_us
            ref = self.sample(self.now_us)
            pos, yaw = ref.pos_ned_m, ref.yaw_rad
            if isinstance(step, Goto):
                lim = limits(self.params, self.speed_override_m_s, step.speed_m_s,
                             self.params.get("MPC_TKO_SPEED") if step.takeoff else None)
                yaw1 = yaw if step.yaw_rad is None else step.yaw_rad
                self.set_traj(Move(pos, step.pos_ned_m, yaw, yaw1, lim), t_us)
                return Progress.BUSY
            if isinstance(step, Stop):
                self.set_traj(Brake(pos, ref.vel_ned_m_s, yaw, 2.0 * self.params.get("MPC_ACC_HOR")), t_us)
                return Progress.BUSY
            if isinstance(step, Then):
                self.steps = list(step.build()) + self.steps
                continue
            if isinstance(step, Land):
                self.set_traj(Descend(pos, yaw, self.params.get("MPC_LAND_SPEED"), self.params.get("MPC_ACC_VERT")), t_us)
                return Progress.BUSY
            if isinstance(step, StartPlan):
                self.step = None
                return Progress.START_PLAN

    def update(self, t_us: int, est: StateEstimate) -> Progress:
        """Move on when the current step is done (Land is ended by the commander's touchdown)."""
        step = self.step
        if step is None:
            return self._start_next(t_us) if self.steps else Progress.BUSY
        elapsed = (t_us - self._step_t0_us) * 1e-6
        done = False
        if isinstance(step, Goto):
            dur = self.traj.duration_s
            if elapsed >= dur:
                p, q = est.pos_ned_m, step.pos_ned_m
                if step.takeoff:  # a climb is judged on altitude (GPS drifts sideways)
                    err = abs(p[2] - q[2])
                else:
                    err = math.sqrt((p[0] - q[0]) ** 2 + (p[1] - q[1]) ** 2 + (p[2] - q[2]) ** 2)
                done = err <= step.accept_m or elapsed >= dur + _ACCEPT_TIMEOUT_S
        elif isinstance(step, Stop):
            done = elapsed >= self.traj.duration_s
        return self._start_next(t_us) if done else Progress.BUSY
