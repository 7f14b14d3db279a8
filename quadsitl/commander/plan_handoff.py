"""The mission planned off the loop: what the Commander asks the daemon's planning worker
(``runtime/planner.py``) for, and how an answer reaches the mission runner.

The daemon plans a mission when it is uploaded (``PlanRequest`` from the start the Commander
predicts) and hands the answer in with the mission (``Commander.set_mission(..., planned)``).
At the mission start the Commander flies that plan, joined to where the vehicle really is
(``guidance.preplan.joined``); if it cannot be joined (another start, other parameters) and
the daemon has a worker (``off_loop``), the start waits, holding where the climb ended, for a
new plan from the worker (``wanted``, answered by ``Commander.offer_plan``). Without a worker
(tests, ``quadsitl fly``) the plan is made in place.
"""

from __future__ import annotations

from collections.abc import Sequence

from mission.flat_reference import Vec3
from mission.geo import GeoPoint
from mission.mavlink_items import Cmd, MissionItem
from quadsitl.control.model import VehicleModel
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.guidance.mission import MissionParams, item_ned, limits_from_model
from quadsitl.guidance.preplan import Planned, PlanRequest, joined, plan_answer
from quadsitl.params import ParamTable


class PlanHandoff:
    """The plan made at upload (``planned``), the request the start waits for (``wanted``),
    and whether the daemon plans in a worker (``off_loop``)."""

    def __init__(self) -> None:
        self.planned: Planned | None = None
        self.wanted: PlanRequest | None = None
        self.off_loop = False

    def offer(self, planned: Planned) -> bool:
        """Keep ``planned``; True when it answers the request the start waits for."""
        self.planned = planned
        if self.wanted is not None and planned.request is self.wanted:
            self.wanted = None
            return True
        return False

    def ready(self, req: PlanRequest) -> Planned | None:
        """The upload's answer for ``req`` (its plan joined to ``req``'s start), or None when
        the mission must be planned again."""
        made = self.planned
        if made is None or not made.request.same_mission(req):
            return None
        if made.plan is None:
            return made  # the upload's verdict: not flyable
        plan = joined(made, req)
        return None if plan is None else Planned(req, plan)

    def answer_for(self, req: PlanRequest) -> Planned | None:
        """What to fly for ``req`` now: the upload's answer joined to its start, else a plan
        made in place; None when the daemon's worker plans it (the start waits: ``wanted``)."""
        ans = self.ready(req)
        if ans is not None:
            return ans
        if self.off_loop:
            self.wanted = req
            return None
        try:
            return plan_answer(req)
        except Exception as exc:  # noqa: BLE001 - a planner bug must not take the vehicle down either
            return Planned(req, None, f"planner failed ({type(exc).__name__}: {exc})")


def plan_request(items: Sequence[MissionItem], offset: int, start: tuple[Vec3, float], *, home: GeoPoint,
                 model: VehicleModel, params: ParamTable) -> PlanRequest:
    """Every input of ``plan_mission`` for ``items`` (renumbered from 0, ``offset`` the seq of
    the first) flown from ``start`` (position, yaw)."""
    pos, yaw = start
    return PlanRequest(items=tuple(items), home=home, limits=limits_from_model(model),
                       params=MissionParams.from_params(params.get), start_pos_ned_m=(pos[0], pos[1], pos[2]),
                       start_yaw_rad=yaw, offset=offset)


def ground_start(first: MissionItem | None, est: StateEstimate | None, home: GeoPoint,
                 params: ParamTable) -> tuple[Vec3, float]:
    """Where a mission started on the ground begins its plan: above the vehicle at the climb's
    altitude (a NAV_TAKEOFF's, else MIS_TAKEOFF_ALT), as ``Commander._task_mission`` climbs."""
    est_pos_ned_m, est_yaw_rad = estimated_pose(est)
    x, y = est_pos_ned_m[0], est_pos_ned_m[1]
    if first is not None and first.command == Cmd.NAV_TAKEOFF:
        z = min(item_ned(first, home, est_pos_ned_m)[2], -0.5)
    else:
        z = -params.get("MIS_TAKEOFF_ALT")
    return (x, y, z), est_yaw_rad


def estimated_pose(est: StateEstimate | None) -> tuple[Vec3, float]:
    """The estimate's position and yaw (the origin, north, before the first estimate)."""
    return (est.pos_ned_m, est.yaw_rad) if est is not None else ((0.0, 0.0, 0.0), 0.0)
