"""Mission items → one plan: which controller flies what, the reference at each time, progress.

``plan_mission(items, home=..., limits=..., params=..., start_pos_ned_m=..., start_yaw_rad=...)``
walks the items in order (PX4 semantics: seq 0 is flown, no home item; the mission starts
from where the vehicle is) and builds a sequence of *pieces*:

- trajectory pieces (``mission.trajectory``: C⁴ degree-9 splines through fly-through
  waypoints, rest at holds and stops, yaw given or facing travel) flown by GPI (or PID);
- path pieces (``mission.paths``: a C⁶ spline through a run of NAV_SPLINE_WAYPOINTs — or of
  waypoints when the choice is tfl — or a USER_1 circle) flown by TFL (or PID) with a speed profile
  along the arc length (DO_CHANGE_SPEED, or USER_2 segments that may stop and reverse), a
  yaw command (USER_3), and a point-stabilising hold at the end. Each path is reached by a
  trajectory piece to its first point.

Every piece is checked through flatness (``mission.feasibility``): trajectories that are too
fast are time-scaled, paths too fast for their curvature (v²κ against the tilt) are slowed,
and both are reported as STATUSTEXT lines; what cannot be flown raises ``PlanError``.

The result is a ``guidance.plan.MissionPlan``: ``setpoint(t_s)`` returns
``(controller_name, ref)`` (a ``FlatReference`` or a ``mission.paths.PathReference``) at ``t_s`` seconds of mission time; ``marks`` says where and
when (in mission time) the reference reaches each item, with the item's acceptance radius,
so a mission runner can report progress from the vehicle's state (``reached`` is the nominal
time of each); ``rests_s`` are the times at which the reference waits at rest (a hold, a
path's end, the mission's end): a runner stops mission time there until the vehicle has
arrived, so holds start on arrival. Which controller
flies each piece comes from the controller choice in force (QS_CTRL, or a USER_4 item), as
``quadsitl.control.registry.controller_for`` tables it. Positions are
NED metres relative to home (ground at z = 0); the item table is ``mission.mavlink_items``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from dataclasses import dataclass, field
from typing import cast

from mission.feasibility import Limits, Verdict, check_trajectory
from mission.flat_reference import Vec3
from mission.geo import GeoPoint, ned_from_geodetic
from mission.mavlink_items import CONTROLLERS, RELATIVE_ALT_FRAMES, Cmd, Frame, MissionItem
from mission.primitives import wrap_pi
from mission.trajectory import Hold, TimeScaled, point_to_point, through_waypoints
from quadsitl.control.registry import RefKind, controller_for
from quadsitl.guidance.paths import PathRun, build_path_piece
from quadsitl.guidance.plan import Mark, MissionPlan, Piece, PlanError
from quadsitl.guidance.settings import LAND_FINAL_ALT_M, MissionParams, Report, limits_from_model

__all__ = ["Mark", "MissionParams", "MissionPlan", "PlanError", "Report", "item_ned", "limits_from_model", "plan_mission"]


# ------------------------------------------------------------------------ the walk
@dataclass
class _Walk:
    home: GeoPoint
    lim: Limits
    prm: MissionParams
    pos: Vec3
    yaw: float
    t: float = 0.0
    speed: float = 0.0
    climb: float = 0.0
    descent: float = 0.0
    yaw_lock: float | None = None
    controller: str | None = None  # chosen by USER_4 (None: params)
    speed_profile: list[tuple[float, float | None]] = field(default_factory=list)
    yaw_profile: tuple[int, float, float, float] | None = None
    pieces: list[Piece] = field(default_factory=list)
    marks: list[Mark] = field(default_factory=list)
    notes: list[str] = field(default_factory=list)
    verdicts: list[Verdict] = field(default_factory=list)
    path_peak_speed: float = 0.0
    path_peak_lateral_m_s2: float = 0.0  # v²κ
    length_m: float = 0.0
    lands: bool = False

    @property
    def ctrl(self) -> str:
        """The controller choice in force: the last USER_4 item, else QS_CTRL's."""
        return self.controller or self.prm.controller

    @property
    def traj_ctrl(self) -> str:
        ctrl = controller_for(self.ctrl, RefKind.TRAJECTORY)
        assert ctrl is not None  # every choice flies trajectories (control.registry)
        return ctrl

    @property
    def path_ctrl(self) -> str | None:
        return controller_for(self.ctrl, RefKind.PATH)

    def add_traj(self, traj, seq: int | None, what: str) -> float:
        """Append a trajectory piece after the feasibility check; returns its time scale."""
        v = check_trajectory(traj, self.lim)
        if not v.feasible:
            raise PlanError(seq, f"{what} cannot be flown: {v.reason}")
        if v.time_scale > 1.0 + 1e-6:
            traj = TimeScaled(traj, v.time_scale)
            self.notes.append(f"item {seq}: {what} slowed {v.time_scale:.2f}x ({v.reason})")
        self.verdicts.append(v)
        self.pieces.append(Piece(self.traj_ctrl, traj, traj.duration_s))
        end = traj.sample(traj.duration_s)
        self.length_m += _traj_length(traj)
        self.t += traj.duration_s
        self.pos, self.yaw = end.pos_ned_m, end.yaw_rad
        return v.time_scale

    def move_to(self, goal: Vec3, seq: int | None, *, yaw: float | None = None, vertical: bool = False,
                what: str = "move") -> None:
        if math.dist(goal, self.pos) < 1e-3 and (yaw is None or abs(wrap_pi(yaw - self.yaw)) < 1e-3):
            return
        if not vertical and yaw is None and self.yaw_lock is None and math.hypot(goal[0] - self.pos[0], goal[1] - self.pos[1]) > 0.5:
            self.turn_to(math.atan2(goal[1] - self.pos[1], goal[0] - self.pos[0]), seq)
        target_yaw = yaw if yaw is not None else (self.yaw_lock if self.yaw_lock is not None else self.yaw)
        vz = self.climb if goal[2] < self.pos[2] else self.descent
        traj = point_to_point(self.pos, goal, max_speed_m_s=vz if vertical else self.speed,
                              max_vertical_speed_m_s=vz, max_acc_m_s2=self.prm.acc_hor_m_s2,
                              yaw_start_rad=self.yaw, yaw_goal_rad=target_yaw,
                              max_yaw_rate_rad_s=self.prm.yaw_rate_rad_s)
        self.add_traj(traj, seq, what)

    def turn_to(self, yaw: float, seq: int | None) -> None:
        if abs(wrap_pi(yaw - self.yaw)) > math.radians(self.prm.turn_in_place_deg):
            self.add_traj(point_to_point(self.pos, self.pos, yaw_start_rad=self.yaw, yaw_goal_rad=yaw,
                                         max_yaw_rate_rad_s=self.prm.yaw_rate_rad_s), seq, "turn")

    def hold(self, seconds: float) -> None:
        if seconds > 0.0:
            self.pieces.append(Piece(self.traj_ctrl, Hold(pos_ned_m=self.pos, yaw_rad=self.yaw, duration_s=seconds), seconds))
            self.t += seconds

    def reach(self, seq: int, pos: Vec3 | None = None, accept_m: float | None = None, t: float | None = None,
              **path) -> None:
        """Item ``seq`` is reached at ``t`` (default now), at ``pos`` (None: not a position)."""
        self.marks.append(Mark(seq, self.t if t is None else t, pos,
                               accept_m or self.prm.acceptance_radius_m, self.prm.alt_acceptance_m, **path))


def _traj_length(traj, n: int = 200) -> float:
    d, prev = 0.0, traj.sample(0.0).pos_ned_m
    for k in range(1, n + 1):
        p = traj.sample(traj.duration_s * k / n).pos_ned_m
        d += math.dist(p, prev)
        prev = p
    return d


def item_ned(item: MissionItem, home: GeoPoint, current: Vec3) -> Vec3:
    """NED position of a positional item; global (0, 0) means "here"; no altitude keeps z."""
    if item.frame == Frame.LOCAL_NED:
        n, e, d = item.local_ned_m
        return (n, e, d if item.z is not None else current[2])
    if item.z is None:
        down = current[2]
    elif item.frame in RELATIVE_ALT_FRAMES:
        down = -item.z
    else:
        down = -(item.z - home.alt_amsl_m)
    if not item.has_position:
        return (current[0], current[1], down)
    n, e, _ = ned_from_geodetic(item.lat_deg, item.lon_deg, home.alt_amsl_m, home)
    return (n, e, down)


def _hold_of(item: MissionItem) -> float:
    return item.param1 or 0.0


def _starts_path(item: MissionItem, w: _Walk) -> bool:
    """Flown as a path: circles, spline waypoints (unless the choice has no path controller:
    gpi flies them as trajectory knots), and waypoints when the choice is tfl."""
    if item.command == Cmd.USER_1_PATH_CIRCLE:
        if w.path_ctrl is None:
            who = "USER_4" if w.controller is not None else "QS_CTRL"
            raise PlanError(item.seq, f"a path circle needs a path controller (tfl or pid), but {who} chose {w.ctrl}")
        return True
    if item.command == Cmd.NAV_SPLINE_WAYPOINT:
        return w.path_ctrl is not None
    return item.command == Cmd.NAV_WAYPOINT and w.ctrl == "tfl"


def _in_leg(item: MissionItem, w: _Walk) -> bool:
    return item.command in (Cmd.NAV_WAYPOINT, Cmd.NAV_SPLINE_WAYPOINT) and not _starts_path(item, w)


def plan_mission(
    items: Sequence[MissionItem],
    *,
    home: GeoPoint,
    limits: Limits,
    params: MissionParams = MissionParams(),
    start_pos_ned_m: Vec3 = (0.0, 0.0, 0.0),
    start_yaw_rad: float = 0.0,
) -> MissionPlan:
    """Plan ``items`` from the vehicle's current position and heading (see module docstring)."""
    w = _Walk(home=home, lim=limits, prm=params, pos=cast(Vec3, tuple(start_pos_ned_m)), yaw=start_yaw_rad,
              speed=params.cruise_speed_m_s, climb=params.climb_speed_m_s, descent=params.descent_speed_m_s)
    i = 0
    while i < len(items):
        item = items[i]
        if item.seq != i:
            raise PlanError(item.seq, f"out of sequence (expected {i})")
        if w.lands:
            raise PlanError(item.seq, "follows a landing (LAND/RTL end the mission)")
        if _starts_path(item, w):
            i = _path(w, items, i)
            continue
        if item.command in (Cmd.NAV_WAYPOINT, Cmd.NAV_SPLINE_WAYPOINT):
            i = _leg(w, items, i)
            continue
        _single(w, item)
        i += 1
    verdicts = w.verdicts
    g, lat = limits.gravity_m_s2, w.path_peak_lateral_m_s2  # a path's turn: thrust m·√(g² + (v²κ)²)
    report = Report(
        length_m=w.length_m, duration_s=w.t,
        peak_speed_m_s=max([v.peaks.speed_m_s for v in verdicts] + [w.path_peak_speed]),
        peak_thrust_n=max([v.peaks.thrust_max_n for v in verdicts] + [limits.mass_kg * math.hypot(g, lat)]),
        peak_tilt_rad=max([v.peaks.tilt_rad for v in verdicts] + [math.atan2(lat, g)]),
        peak_rate_rad_s=max([v.peaks.rate_rad_s for v in verdicts] + [0.0]),
        controllers=tuple(dict.fromkeys(p.controller for p in w.pieces)),
        notes=tuple(w.notes),
    )
    return MissionPlan(w.pieces, sorted(w.marks, key=lambda m: m.t_s), report, w.pos, w.yaw, w.lands, w.traj_ctrl)


def _leg(w: _Walk, items: Sequence[MissionItem], i: int) -> int:
    """A run of fly-through waypoints ending at a hold, a non-waypoint item or the end."""
    pts: list[Vec3] = [w.pos]
    yaws: list[float | None] = [None]
    marks: list[tuple[MissionItem, int]] = []  # (item, knot index) — duplicates share a knot
    speeds: list[float] = []  # per segment: a DO_CHANGE_SPEED between waypoints does not stop
    j = i
    while j < len(items):
        it = items[j]
        if (it.command == Cmd.DO_CHANGE_SPEED and len(pts) > 1 and j + 1 < len(items)
                and _in_leg(items[j + 1], w)):
            _change_speed(w, it)
            marks.append((it, -1))
            j += 1
            continue
        if not _in_leg(it, w):
            break
        p = item_ned(it, w.home, pts[-1])
        if math.dist(p, pts[-1]) >= 1e-3:
            pts.append(p)
            speeds.append(w.speed)
            given = math.radians(it.param4) if it.command == Cmd.NAV_WAYPOINT and it.param4 is not None else None
            yaws.append(given if given is not None else w.yaw_lock)
        marks.append((it, len(pts) - 1))
        j += 1
        if _hold_of(it) > 0:
            break
    t_knots: tuple[float, ...] = (0.0,)
    scale = 1.0
    t0 = w.t
    if len(pts) >= 2:
        if yaws[1] is None and w.yaw_lock is None:  # face the first chord before leaving the stop
            chord = (pts[1][0] - pts[0][0], pts[1][1] - pts[0][1])
            if math.hypot(*chord) > 0.5:
                w.turn_to(math.atan2(chord[1], chord[0]), marks[0][0].seq)
        yaws[0] = w.yaw
        t0 = w.t
        traj = through_waypoints(pts, cruise_speed_m_s=speeds, max_acc_m_s2=w.prm.acc_hor_m_s2, yaws_rad=yaws)
        t_knots = traj.knots_s
        scale = w.add_traj(traj, marks[0][0].seq, f"leg to item {marks[-1][0].seq}")
    for n, (it, k) in enumerate(marks):
        if k < 0:  # a speed change between waypoints: where the knot before it is
            k = marks[n - 1][1]
            w.reach(it.seq, t=t0 + t_knots[k] * scale)
            continue
        accept = it.param2 if it.command == Cmd.NAV_WAYPOINT and it.param2 and it.param2 > 0 else None
        w.reach(it.seq, pts[k], accept, t=t0 + t_knots[k] * scale, rest=k == len(pts) - 1)
    w.hold(_hold_of(items[j - 1]))
    return j


def _single(w: _Walk, item: MissionItem) -> None:
    cmd, seq = item.command, item.seq
    if cmd == Cmd.NAV_TAKEOFF:
        alt_pos = item_ned(item, w.home, w.pos)
        goal = (w.pos[0], w.pos[1], min(alt_pos[2], -0.5))
        yaw = math.radians(item.param4) if item.param4 is not None else None
        w.move_to(goal, seq, yaw=yaw, vertical=True, what="take-off")
    elif cmd == Cmd.NAV_LOITER_TIME:
        w.move_to(item_ned(item, w.home, w.pos), seq, what="move to loiter")
        w.reach(seq, w.pos)
        w.hold(item.param1 or 0.0)
        return
    elif cmd == Cmd.NAV_LAND:
        if item.has_position:
            p = item_ned(item, w.home, w.pos)
            w.move_to((p[0], p[1], w.pos[2]), seq, what="move to land")
        yaw = math.radians(item.param4) if item.param4 is not None else None
        _descend_to_land(w, seq, yaw, "landing")
    elif cmd == Cmd.NAV_RETURN_TO_LAUNCH:
        alt = max(-w.pos[2], w.prm.rtl_alt_m if math.hypot(w.pos[0], w.pos[1]) > 1.0 else 0.0)
        w.move_to((w.pos[0], w.pos[1], -alt), seq, vertical=True, what="RTL climb")
        w.move_to((0.0, 0.0, w.pos[2]), seq, what="return")
        _descend_to_land(w, seq, None, "RTL landing")
    elif cmd == Cmd.NAV_DELAY:
        w.hold(item.param1 or 0.0)
    elif cmd == Cmd.CONDITION_YAW:
        target = math.radians(item.param1 or 0.0)
        if item.param4 == 1.0:
            sense = item.param3 if item.param3 else 1.0
            target = w.yaw + sense * target
        rate = math.radians(item.param2) if item.param2 else w.prm.yaw_rate_rad_s
        goal_yaw = target if item.param4 == 1.0 else w.yaw + wrap_pi(target - w.yaw)
        if abs(goal_yaw - w.yaw) > 1e-6:
            w.add_traj(_yaw_turn(w.pos, w.yaw, goal_yaw, rate), seq, "yaw turn")
        w.yaw_lock = wrap_pi(w.yaw)
    elif cmd == Cmd.DO_CHANGE_SPEED:
        _change_speed(w, item)
    elif cmd == Cmd.USER_2_SPEED_PROFILE:
        w.speed_profile.append((item.param1 or 0.0, item.param2))
    elif cmd == Cmd.USER_3_YAW_PROFILE:
        w.yaw_profile = (int(item.param1 or 0), item.param2 or 0.0, item.param3 or 0.0, item.param4 or 0.0)
    elif cmd == Cmd.USER_4_CONTROLLER:
        w.controller = CONTROLLERS[int(item.param1 or 0)]
    else:  # pragma: no cover - mavlink_items refuses everything else
        raise PlanError(seq, f"command {cmd} not supported")
    positional = cmd in (Cmd.NAV_TAKEOFF, Cmd.NAV_LAND, Cmd.NAV_RETURN_TO_LAUNCH)
    w.reach(seq, w.pos if positional else None)


def _descend_to_land(w: _Walk, seq: int, yaw: float | None, what: str) -> None:
    """Descend to LAND_FINAL_ALT_M (if higher); the commander lands from there, as it lands
    from any mode: at MPC_LAND_SPEED into the ground until touchdown is detected, flown by
    QS_CTRL_GND's controller (a descent planned to rest at z = 0 would hover at the ground
    on a noisy altitude instead of landing)."""
    w.move_to((w.pos[0], w.pos[1], max(w.pos[2], -LAND_FINAL_ALT_M)), seq, yaw=yaw, vertical=True, what=what)
    w.lands = True


def _change_speed(w: _Walk, item: MissionItem) -> None:
    """DO_CHANGE_SPEED: p1 0/1 horizontal, 2 climb, 3 descent; p2 m/s, −1 no change, −2 defaults."""
    v = item.param2
    kind = int(item.param1 or 1.0)
    if v is not None and v == -2.0:
        w.speed, w.climb, w.descent = w.prm.cruise_speed_m_s, w.prm.climb_speed_m_s, w.prm.descent_speed_m_s
    elif v is not None and v > 0.0:
        if kind in (0, 1):
            w.speed = v
        elif kind == 2:
            w.climb = v
        else:
            w.descent = v


def _yaw_turn(pos: Vec3, yaw0: float, yaw1: float, rate: float):
    from mission.primitives import SMOOTHSTEP9_PEAK_RATE
    from mission.trajectory import PolyChannel, SplineTrajectory

    duration = max(abs(yaw1 - yaw0) * SMOOTHSTEP9_PEAK_RATE / rate, 1e-3)
    return SplineTrajectory(
        x=PolyChannel.smoothstep(0.0, duration, pos[0], pos[0]),
        y=PolyChannel.smoothstep(0.0, duration, pos[1], pos[1]),
        z=PolyChannel.smoothstep(0.0, duration, pos[2], pos[2]),
        yaw=PolyChannel.smoothstep(0.0, duration, yaw0, yaw1),
    )


def _path(w: _Walk, items: Sequence[MissionItem], i: int) -> int:
    """A path piece (spline run or circle) flown by the path controller (TFL, or PID), reached
    by a trajectory to its start."""
    item = items[i]
    if item.command == Cmd.USER_1_PATH_CIRCLE:
        centre = item_ned(item, w.home, w.pos)
        run = PathRun(kind="circle", points=(centre,), seqs=(item.seq,), hold_s=0.0,
                      radius_m=item.param1 or 1.0, clockwise=(item.param2 or 1.0) > 0,
                      turns=item.param3 or 1.0, start_bearing_rad=math.radians(item.param4 or 0.0))
        j = i + 1
    else:
        pts: list[Vec3] = []
        seqs: list[int] = []
        j = i
        while j < len(items) and items[j].command != Cmd.USER_1_PATH_CIRCLE and _starts_path(items[j], w):
            pts.append(item_ned(items[j], w.home, pts[-1] if pts else w.pos))
            seqs.append(items[j].seq)
            j += 1
            if _hold_of(items[j - 1]) > 0:
                break
        run = PathRun(kind="spline", points=tuple(pts), seqs=tuple(seqs), hold_s=_hold_of(items[j - 1]))
    try:
        piece = build_path_piece(run, speed_m_s=w.speed, profile=tuple(w.speed_profile), yaw_profile=w.yaw_profile,
                                 lim=w.lim, acc_m_s2=min(w.prm.acc_hor_m_s2, 1.5))
    except ValueError as exc:
        raise PlanError(run.seqs[0], str(exc)) from None
    w.speed_profile.clear()
    # reach the start of the path, at rest, with the heading the path's yaw command wants there
    w.move_to(piece.start_pos_ned_m, run.seqs[0], yaw=piece.start_yaw_rad, what="move to the path start")
    t0 = w.t
    path_ctrl = w.path_ctrl
    assert path_ctrl is not None  # _starts_path made it a path
    w.pieces.append(Piece(path_ctrl, piece, piece.duration_s))
    w.notes.extend(f"item {run.seqs[0]}: {n}" for n in piece.notes)
    w.length_m += piece.length_flown_m
    w.path_peak_speed = max(w.path_peak_speed, piece.peak_speed_m_s)
    w.path_peak_lateral_m_s2 = max(w.path_peak_lateral_m_s2, piece.peak_speed_m_s**2 * piece.curvature_max_per_m)
    index = len(w.pieces) - 1
    knots = dict(zip(run.seqs, run.points)) if run.kind == "spline" else {}
    for (seq, t), (_, s_m) in zip(piece.reached, piece.knots_s):
        at = knots.get(seq, piece.end_pos_ned_m)  # a circle is reached at its end
        # the point hold at the end brings the vehicle past every knot short of s_end: wait for
        # those; knots beyond it (a profile that turns back) are not passed again
        w.reach(seq, at, t=t0 + t, piece=index, s_m=s_m, rest=s_m <= piece.s_end_m + 1e-6)
    w.t += piece.duration_s
    w.pos, w.yaw = piece.end_pos_ned_m, piece.end_yaw_rad
    return j
