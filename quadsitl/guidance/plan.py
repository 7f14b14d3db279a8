"""The planned mission: its pieces, where and when each item is reached, and its rests.

``MissionPlan`` is what ``guidance.mission.plan_mission`` builds and a mission runner flies:
``setpoint(t_s)`` gives ``(controller_name, ref)`` (a ``FlatReference`` or a
``mission.paths.PathReference``) at ``t_s`` seconds of mission time; ``marks`` (``Mark``) say
where and when the reference reaches each item, with its acceptance radius; ``rests_s`` are
the times at which the reference waits at rest (a hold, a path's start and end, the end).
"""

from __future__ import annotations

import bisect
from collections.abc import Sequence
from dataclasses import dataclass

from mission.flat_reference import Trajectory, Vec3
from mission.trajectory import Hold, start_times
from quadsitl.guidance.paths import PathPiece
from quadsitl.guidance.settings import Report


class PlanError(ValueError):
    """The mission cannot be flown; ``seq`` is the offending item (None: the whole mission)."""

    def __init__(self, seq: int | None, reason: str) -> None:
        self.seq = seq
        self.reason = reason
        super().__init__(f"item {seq}: {reason}" if seq is not None else reason)


@dataclass(frozen=True, slots=True)
class Mark:
    """Where and when (nominal mission time ``t_s``) the reference reaches item ``seq``.

    ``pos_ned_m`` None: an item without a position (speed, yaw, delay...), reached when the
    reference gets there once the items before it are reached. ``accept_m``: horizontal
    acceptance radius (the waypoint's param 2, else NAV_ACC_RAD); ``alt_accept_m`` vertical
    (NAV_MC_ALT_RAD), as PX4's multicopter missions. On a path piece (``piece`` its index),
    a knot past the path's start is reached only when the vehicle's along-path position has
    passed ``s_m`` too. ``rest``: the vehicle still gets there while the reference waits at the
    next rest (a stop, a hold, a path's knots up to where its point hold ends), so a runner may
    wait for it; a fly-through waypoint (or a knot beyond where a speed profile turns back) is
    passed once, and one the vehicle has not reached by the next rest will not be reached.
    """

    seq: int
    t_s: float
    pos_ned_m: Vec3 | None = None
    accept_m: float = 10.0
    alt_accept_m: float = 0.8
    piece: int | None = None
    s_m: float = 0.0
    rest: bool = True


@dataclass(frozen=True, slots=True)
class Piece:
    controller: str
    body: Trajectory | PathPiece
    duration_s: float


class MissionPlan:
    """The planned mission: setpoints in mission time, item progress, the feasibility report."""

    def __init__(self, pieces: Sequence[Piece], marks: Sequence[Mark], report: Report,
                 end_pos_ned_m: Vec3, end_yaw_rad: float, lands: bool, hold_controller: str) -> None:
        self.pieces = tuple(pieces)
        self.starts_s, self.duration_s = start_times(p.duration_s for p in self.pieces)
        self.marks = tuple(marks)  # in time order
        self.reached = tuple((m.seq, m.t_s) for m in self.marks)  # (seq, nominal t_s)
        rests = [self.duration_s]
        for p, t0 in zip(self.pieces, self.starts_s):
            if isinstance(p.body, Hold):
                rests.append(t0)
            elif isinstance(p.body, PathPiece):
                rests += [t0, t0 + p.body.t_motion_s]
        self.rests_s = tuple(sorted(set(rests)))
        self.report = report
        self.end_pos_ned_m = end_pos_ned_m
        self.end_yaw_rad = end_yaw_rad
        self.lands = lands  # True when the mission ends with a landing (LAND, RTL) from its end point
        self.hold_controller = hold_controller  # holds the end of a plan without pieces
        self._final = Hold(pos_ned_m=end_pos_ned_m, yaw_rad=end_yaw_rad)

    @property
    def controller(self) -> str:
        """The controller that flies most of the mission (by time)."""
        by: dict[str, float] = {}
        for p in self.pieces:
            by[p.controller] = by.get(p.controller, 0.0) + p.duration_s
        return max(by, key=lambda c: by[c]) if by else self.hold_controller

    @property
    def statustexts(self) -> tuple[str, ...]:
        return self.report.notes

    def setpoint(self, t_s: float, *, mission_start_s: float = 0.0) -> tuple[str, object]:
        """(controller, ref) at ``t_s`` seconds after the mission started.

        ``mission_start_s`` is the start in the time base the controller sees (simulated
        seconds since boot): a ``PathReference``'s speed profile runs from there.
        """
        if not self.pieces or t_s >= self.duration_s:
            last = self.pieces[-1] if self.pieces else None
            if last is not None and isinstance(last.body, PathPiece):
                i = len(self.pieces) - 1
                return last.controller, last.body.final_ref(mission_start_s + self.starts_s[i])
            ctrl = last.controller if last else self.hold_controller
            return ctrl, self._final.sample(0.0)
        i = max(bisect.bisect_right(self.starts_s, t_s) - 1, 0)
        p = self.pieces[i]
        if isinstance(p.body, PathPiece):
            return p.controller, p.body.ref(t_s - self.starts_s[i], mission_start_s + self.starts_s[i])
        return p.controller, p.body.sample(t_s - self.starts_s[i])

    def piece_at(self, t_s: float) -> int:
        """Index of the piece flown at ``t_s`` (the last one after the end)."""
        return max(bisect.bisect_right(self.starts_s, t_s) - 1, 0)

    def current_seq(self, t_s: float) -> int:
        """The item being flown at ``t_s`` (MISSION_CURRENT): one past the last reached."""
        last = -1
        for seq, t in self.reached:
            if t <= t_s:
                last = seq
        return last + 1
