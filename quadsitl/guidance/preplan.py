"""Missions planned ahead: what a plan was made from, and joining it to where the vehicle is.

Planning a long mission takes time (``plan_mission`` on 500 waypoints: under a second of
CPU), so the vehicle plans when the mission is uploaded, in a worker (``runtime/planner.py``),
not when it starts. A ``PlanRequest`` holds every input of ``plan_mission`` — the items from
the first one flown, home, the limits, the parameters and the start the commander predicts —
and is what goes to the worker; ``Planned`` is the answer (a plan, or the item and the reason
it cannot be flown).

When the mission starts, the vehicle is rarely exactly where it was predicted to start (the
estimate moves between the upload and the take-off). ``joined`` flies a plan made for a start
within ``JOIN_RADIUS_M`` (and ``JOIN_YAW_RAD``) of the real one: a rest-to-rest move to the
planned start, checked like every piece, then the plan, its item times shifted by the move.
Farther away, or with other items or parameters, the plan is made again.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Sequence
from dataclasses import dataclass

from mission.feasibility import Limits, check_trajectory
from mission.flat_reference import Vec3
from mission.geo import GeoPoint
from mission.mavlink_items import MissionItem
from mission.primitives import wrap_pi
from mission.trajectory import TimeScaled, point_to_point
from quadsitl.control.registry import RefKind, controller_for
from quadsitl.guidance.mission import MissionParams, plan_mission
from quadsitl.guidance.plan import Mark, MissionPlan, Piece, PlanError

JOIN_RADIUS_M = 1.0  # a plan made for a start this close is joined by a short move
JOIN_YAW_RAD = math.radians(15.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class PlanRequest:
    """The inputs of one ``plan_mission`` call (``items`` renumbered from 0)."""

    items: tuple[MissionItem, ...]
    home: GeoPoint
    limits: Limits
    params: MissionParams
    start_pos_ned_m: Vec3
    start_yaw_rad: float
    offset: int = 0  # the mission seq of items[0]

    def same_mission(self, other: PlanRequest) -> bool:
        """Everything but the start is the same: a plan for ``other`` may be joined for this one."""
        return (self.items == other.items and self.home == other.home and self.limits == other.limits
                and self.params == other.params and self.offset == other.offset)


@dataclass(frozen=True, slots=True)
class Planned:
    """An answer to ``request``: ``plan`` or (``error_seq``, ``error``); ``cpu_s`` it took."""

    request: PlanRequest
    plan: MissionPlan | None
    error: str | None = None
    error_seq: int | None = None
    cpu_s: float = 0.0

    @property
    def refusal(self) -> str | None:
        """Why the mission cannot be flown, as a STATUSTEXT says it ("item 3: follows a
        landing"); None when there is a plan."""
        if self.plan is not None:
            return None
        reason = self.error or "cannot be planned"
        return f"item {self.error_seq}: {reason}" if self.error_seq is not None else reason


def plan_request(req: PlanRequest) -> MissionPlan:
    """``plan_mission`` on the request's inputs (the signature callers know)."""
    return plan_mission(req.items, home=req.home, limits=req.limits, params=req.params,
                        start_pos_ned_m=req.start_pos_ned_m, start_yaw_rad=req.start_yaw_rad)


def plan_answer(req: PlanRequest, cpu_clock=None) -> Planned:
    """Plan ``req``; a mission that cannot be flown is an answer too (never an exception)."""
    t0 = cpu_clock() if cpu_clock else 0.0
    try:
        plan = plan_request(req)
    except PlanError as exc:
        seq = None if exc.seq is None else exc.seq + req.offset
        return Planned(req, None, exc.reason, seq)
    except ValueError as exc:
        return Planned(req, None, str(exc), None)
    return Planned(req, plan, cpu_s=(cpu_clock() - t0) if cpu_clock else 0.0)


def joined(planned: Planned, req: PlanRequest) -> MissionPlan | None:
    """``planned``'s plan flown from ``req``'s start, or None when it must be planned again."""
    plan, made = planned.plan, planned.request
    if plan is None or not made.same_mission(req):
        return None
    gap = math.dist(req.start_pos_ned_m, made.start_pos_ned_m)
    turn = abs(wrap_pi(made.start_yaw_rad - req.start_yaw_rad))
    if gap > JOIN_RADIUS_M or turn > JOIN_YAW_RAD:
        return None
    if gap < 1e-9 and turn < 1e-9:
        return plan
    prm = req.params
    move = point_to_point(req.start_pos_ned_m, made.start_pos_ned_m, max_speed_m_s=prm.cruise_speed_m_s,
                          max_vertical_speed_m_s=min(prm.climb_speed_m_s, prm.descent_speed_m_s),
                          max_acc_m_s2=prm.acc_hor_m_s2, yaw_start_rad=req.start_yaw_rad,
                          yaw_goal_rad=made.start_yaw_rad, max_yaw_rate_rad_s=prm.yaw_rate_rad_s)
    verdict = check_trajectory(move, req.limits)
    if not verdict.feasible:
        return None
    flown = TimeScaled(move, verdict.time_scale) if verdict.time_scale > 1.0 + 1e-6 else move
    ctrl = controller_for(prm.controller, RefKind.TRAJECTORY)
    return None if ctrl is None else prepend(plan, flown, ctrl)


def prepend(plan: MissionPlan, traj, controller: str) -> MissionPlan:
    """``plan`` after the trajectory ``traj``: every item time later by its duration, every
    path mark on the piece one later."""
    dt = traj.duration_s
    pieces: Sequence[Piece] = (Piece(controller, traj, dt), *plan.pieces)
    marks = tuple(_shifted(m, dt) for m in plan.marks)
    return MissionPlan(pieces, marks, plan.report, plan.end_pos_ned_m, plan.end_yaw_rad, plan.lands,
                       plan.hold_controller)


def _shifted(mark: Mark, dt_s: float) -> Mark:
    piece = None if mark.piece is None else mark.piece + 1
    return dataclasses.replace(mark, t_s=mark.t_s + dt_s, piece=piece)
