"""The mission runner: flies an already-planned mission (``guidance.mission.MissionPlan``) and
reports its progress from the vehicle's state, as PX4 does.

A plain object owning the uploaded items, the current item (MISSION_CURRENT), the mission
state and the plan being flown with its *mission time* τ. The plan comes from
``guidance.mission.plan_mission`` (the one mission executor); the runner samples it, governs
its time, reports progress and says when the plan hands the vehicle back (``Outcome``).

**Progress** (``MissionPlan.marks``, in order): an item is reached when the reference has got
there (τ past the item's nominal time) and the *estimate* is within the item's acceptance
radius (horizontal: the waypoint's param 2, else NAV_ACC_RAD; vertical NAV_MC_ALT_RAD); a knot
of a path past its start also needs the vehicle's along-path position (its projection on the
curve, tracked from the path's start) to have passed the knot. An item without a position
(speed, yaw, delay...) is reached when τ passes it once the items before it are. A knot the
vehicle passed without coming within its radius is given up (a WARNING, no
MISSION_ITEM_REACHED) when a later one is reached. MISSION_ITEM_REACHED and MISSION_CURRENT
follow that, never the clock.

**Rests** (``MissionPlan.rests_s``: a hold's start, a path's start and end, the mission's end):
τ stops there until every item up to it is reached, so a hold or a loiter time starts on
arrival and the next piece starts from where the vehicle is. A vehicle that does not arrive
within ``_REST_MAX_S`` (``_END_MAX_S`` at the end) gives the items up, with a WARNING; items
the reference only passes through (fly-through waypoints, a path's inner knots, knots a
speed profile never reaches) are given up at once at the next rest if not reached by then.

**Governor**: on trajectory pieces τ runs at a rate r in [0, 1]: 1 while the estimate is within
``GOVERNOR_ERR_M`` of the reference, falling linearly to 0 at twice that; r changes no faster
than keeps the braking it adds (ṙ·v) within twice MPC_ACC_HOR (the vehicle is behind the
reference: a reference that brakes harder than it could is only caught up sooner). The
reference is the plan's at τ with its derivatives scaled by the chain rule (v·r, a·r² + v·ṙ,
jerk·r³, snap·r⁴), so a lagging vehicle is waited for instead of chased. TFL path pieces run at r = 1: their reference is the
vehicle's own projection on the path, which cannot run away.
"""

from __future__ import annotations

import bisect
import dataclasses
import enum
import math
from collections.abc import Sequence

from mission.flat_reference import FlatReference, Vec3, flat_reference
from mission.mavlink_items import MissionItem
from mission.paths import project
from quadsitl.commander.state import Event, ItemReached, MissionState, Severity, StatusText
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.guidance.paths import PathPiece
from quadsitl.guidance.plan import Mark, MissionPlan
from quadsitl.guidance.settings import GOVERNOR_ERR_M
from quadsitl.params import ParamTable

_REST_MAX_S = 20.0  # longest wait at a rest for a vehicle that does not arrive
_END_MAX_S = 10.0  # ... at the mission's end
_STOPPED_SAY_S = 5.0  # a governor stopped this long says so (the vehicle cannot close the gap)
_PASS_TOL_M = 0.05  # a path knot is passed this close along the path (TFL's point hold converges)


class Outcome(enum.Enum):
    FLYING = "flying"  # the plan flies the vehicle
    LAND_NOW = "land_now"  # the plan ended above its landing point: the commander lands from there
    LANDED = "landed"  # the plan's descent touched down: the mission is finished


def time_scaled(ref: FlatReference, r: float, r_dot: float) -> FlatReference:
    """The reference of a trajectory flown at rate dτ/dt = r (chain rule; r̈ neglected)."""
    v, a, j, s = ref.vel_ned_m_s, ref.acc_ned_m_s2, ref.jerk_ned_m_s3, ref.snap_ned_m_s4
    r2 = r * r
    return flat_reference(
        ref.pos_ned_m, (v[0] * r, v[1] * r, v[2] * r),
        (a[0] * r2 + v[0] * r_dot, a[1] * r2 + v[1] * r_dot, a[2] * r2 + v[2] * r_dot),
        (j[0] * r2 * r, j[1] * r2 * r, j[2] * r2 * r), (s[0] * r2 * r2, s[1] * r2 * r2, s[2] * r2 * r2),
        ref.yaw_rad, ref.yaw_rate_rad_s * r, ref.yaw_acc_rad_s2 * r2 + ref.yaw_rate_rad_s * r_dot)


class MissionRunner:
    def __init__(self, params: ParamTable, events: list[Event]) -> None:
        self.params = params
        self._events = events  # the commander's outbox (shared)
        self.items: tuple[MissionItem, ...] = ()
        self.seq = 0
        self.state = MissionState.NO_MISSION
        self.plan: MissionPlan | None = None  # being flown
        self.land_from: tuple[Vec3, float] = ((0.0, 0.0, 0.0), 0.0)  # where a LAND_NOW hands over
        self.rate = 1.0  # dτ/dt, the governor's
        self.start(None, 0, 0)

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

    def start(self, plan: MissionPlan | None, offset: int, t_us: int) -> None:
        """Fly ``plan`` (planned from item ``offset``) from ``t_us``."""
        self.plan = plan
        self._off = offset
        self._t0_us = self._ta_us = t_us  # τ(t) = (t_a − t0) + r (t − t_a), capped at _cap_s
        self.rate, self._rate_dot = 1.0, 0.0
        self._cap_s = math.inf
        self._next = 0  # the first mark not yet reached (or given up)
        self._waited_s = 0.0
        self._stopped_s, self._said_stopped = 0.0, False  # the governor's full stop, and its warning
        self._reached_last = True  # the last mark handled was reached (not given up)
        self._path_i: int | None = None  # the path piece whose along-path position is tracked
        self._path_lam = self._path_lam0 = 0.0
        self._path_s = 0.0

    def stop(self) -> None:
        self.plan = None

    def pause(self) -> None:
        self.plan = None
        if self.state is MissionState.ACTIVE:
            self.state = MissionState.PAUSED

    # ---------------------------------------------------------------- the setpoint
    def tau(self, t_us: int) -> float:
        """Mission time at ``t_us``."""
        return min(((self._ta_us - self._t0_us) + self.rate * (t_us - self._ta_us)) * 1e-6, self._cap_s)

    @property
    def _flown(self) -> MissionPlan:
        """The plan being flown (the methods below run only while one flies)."""
        assert self.plan is not None
        return self.plan

    def setpoint(self, t_us: int) -> tuple[str, object]:
        ctrl, ref = self._flown.setpoint(self.tau(t_us), mission_start_s=self._t0_us * 1e-6)
        if isinstance(ref, FlatReference) and (self.rate != 1.0 or self._rate_dot != 0.0):
            ref = time_scaled(ref, self.rate, self._rate_dot)
        return ctrl, ref

    def reference(self, t_us: int, est: StateEstimate | None) -> FlatReference:
        """The flat reference now; on a path piece, the vehicle's own state."""
        _, ref = self.setpoint(t_us)
        if isinstance(ref, FlatReference):
            return ref
        pos = est.pos_ned_m if est is not None else (0.0, 0.0, 0.0)
        return FlatReference(pos_ned_m=pos, yaw_rad=est.yaw_rad if est is not None else 0.0)

    # ---------------------------------------------------------------- each update
    def update(self, t_us: int, est: StateEstimate, *, on_ground: bool, flying: bool) -> Outcome:
        plan = self._flown
        dt_s = max((t_us - self._ta_us) * 1e-6, 0.0)
        tau = self.tau(t_us)
        self._track_path(tau, est)
        self._progress(tau, est)
        self._govern(t_us, tau, dt_s, est)
        tau = self.tau(t_us)
        marks, last_seq = plan.marks, len(self.items) - 1
        if self.items:
            self.seq = min(self._off + marks[self._next].seq, last_seq) if self._next < len(marks) else last_seq
        done = self._next >= len(marks)
        if tau >= plan.duration_s and done and self.state is MissionState.ACTIVE and not plan.lands:
            err = math.dist(est.pos_ned_m, plan.end_pos_ned_m)
            self.state = MissionState.COMPLETE
            self._say(Severity.INFO, "Mission finished" if self._reached_last
                      else f"Mission finished {err:.1f} m from its end")
        if plan.lands and tau >= plan.duration_s and done and flying and self.state is MissionState.ACTIVE:
            # the plan ends above its landing point: land from there like every landing
            # (Land step: QS_CTRL_GND's controller, touchdown detection, disarm)
            self.plan = None
            self.land_from = (plan.end_pos_ned_m, plan.end_yaw_rad)
            return Outcome.LAND_NOW
        if plan.lands and flying and self.reference(t_us, est).pos_ned_m[2] > -0.5:
            # the plan's reference is at the ground: touchdown ends the mission
            v = est.vel_ned_m_s
            if on_ground and abs(v[2]) < 0.5 and math.hypot(v[0], v[1]) < 0.5:
                for m in marks[self._next:]:  # landing items are reached on touchdown
                    self._events.append(ItemReached(m.seq + self._off))
                self._next = len(marks)
                self.seq = last_seq
                self.state = MissionState.COMPLETE
                self._say(Severity.INFO, "Landing detected: mission finished")
                return Outcome.LANDED
        return Outcome.FLYING

    def _met(self, m: Mark, tau: float, est: StateEstimate) -> bool:
        if tau < m.t_s - 1e-9:
            return False
        if m.pos_ned_m is None:
            return True
        p, q = est.pos_ned_m, m.pos_ned_m
        if math.hypot(p[0] - q[0], p[1] - q[1]) > m.accept_m or abs(p[2] - q[2]) > m.alt_accept_m:
            return False
        if m.piece is not None and m.s_m > 1e-6:
            return self._path_i == m.piece and self._path_s >= m.s_m - _PASS_TOL_M
        return True

    def _progress(self, tau: float, est: StateEstimate) -> None:
        marks = self._flown.marks
        while self._next < len(marks):
            m = marks[self._next]
            if self._met(m, tau, est):
                self._reach(m)
                continue
            # a later position reached: the vehicle passed this one without coming within its radius
            later = next((k for k in range(self._next + 1, len(marks)) if marks[k].pos_ned_m is not None), None)
            if later is None or not self._met(marks[later], tau, est):
                return
            while self._next < later:
                self._give_up(marks[self._next], est)

    def _reach(self, m: Mark) -> None:
        self._events.append(ItemReached(m.seq + self._off))
        self._next += 1
        self._waited_s = 0.0
        self._reached_last = True

    def _give_up(self, m: Mark, est: StateEstimate) -> None:
        if m.pos_ned_m is None:
            self._reach(m)  # an action (speed, yaw...): done where the plan did it
            return
        miss = math.dist(est.pos_ned_m, m.pos_ned_m)
        self._say(Severity.WARNING, f"Mission item {m.seq + self._off} not reached ({miss:.1f} m away): going on")
        self._next += 1
        self._waited_s = 0.0
        self._reached_last = False

    def _track_path(self, tau: float, est: StateEstimate) -> None:
        """The vehicle's along-path position on the path piece flown (warm-started projection)."""
        pieces = self._flown.pieces
        body = pieces[self._flown.piece_at(tau)].body if pieces else None
        if not isinstance(body, PathPiece):
            return
        i = self._flown.piece_at(tau)
        curve = body.curve
        if self._path_i != i:
            self._path_i = i
            self._path_lam = self._path_lam0 = curve.param_at_arc(0.0)
        self._path_lam = project(curve, est.pos_ned_m, guess=self._path_lam).lam
        self._path_s = curve.arc_length(self._path_lam) - curve.arc_length(self._path_lam0)

    def _rest_ahead(self) -> float:
        """The first rest at or after the next mark (inf when every mark is done)."""
        plan = self._flown
        if self._next >= len(plan.marks):
            return math.inf
        k = bisect.bisect_left(plan.rests_s, plan.marks[self._next].t_s - 1e-9)
        return plan.rests_s[k] if k < len(plan.rests_s) else plan.duration_s

    def _govern(self, t_us: int, tau: float, dt_s: float, est: StateEstimate) -> None:
        """The rate of mission time for the next interval, and the rest it may not pass."""
        plan = self._flown
        marks = plan.marks
        cap = self._rest_ahead()
        while self._next < len(marks) and tau >= cap - 1e-9 and not marks[self._next].rest:
            self._give_up(marks[self._next], est)  # passed by the reference, never to come back
            cap = self._rest_ahead()
        rate, rate_dot = 1.0, 0.0
        if self._next < len(marks) and tau >= cap - 1e-9:  # at a rest, waiting for the vehicle
            tau, rate = cap, 0.0
            self._waited_s += dt_s
            if self._waited_s > (_END_MAX_S if cap >= plan.duration_s else _REST_MAX_S):
                while self._next < len(marks) and marks[self._next].t_s <= cap + 1e-9:
                    self._give_up(marks[self._next], est)
        elif plan.pieces and not isinstance(plan.pieces[plan.piece_at(tau)].body, PathPiece):
            _, nominal = plan.setpoint(tau)
            assert isinstance(nominal, FlatReference)  # not a path piece: a trajectory's sample
            err = math.dist(nominal.pos_ned_m, est.pos_ned_m)
            target = min(1.0, max(0.0, 2.0 - err / GOVERNOR_ERR_M))
            speed = math.sqrt(sum(v * v for v in nominal.vel_ned_m_s))
            step = 2.0 * self.params.get("MPC_ACC_HOR") / max(speed, 0.5) * dt_s  # |ṙ v| ≤ 2 MPC_ACC_HOR
            rate = self.rate + min(max(target - self.rate, -step), step)
            rate_dot = (rate - self.rate) / dt_s if dt_s > 0.0 else 0.0
            self._stopped_s = self._stopped_s + dt_s if rate < 0.05 else 0.0
            if self._stopped_s > _STOPPED_SAY_S and not self._said_stopped:
                self._said_stopped = True  # once per stop: the ground station sees why nothing moves
                self._say(Severity.WARNING, f"Mission waits: vehicle {err:.1f} m from its reference")
            elif self._stopped_s == 0.0:
                self._said_stopped = False
        # re-anchor: τ(t_us) = tau exactly (t0 integral, unchanged while the rate is 1)
        self._t0_us = t_us - round(tau * 1e6)
        self._ta_us = t_us
        self.rate, self._rate_dot = rate, rate_dot
        self._cap_s = cap

    def _say(self, severity: Severity, text: str) -> None:
        self._events.append(StatusText(severity, text))
