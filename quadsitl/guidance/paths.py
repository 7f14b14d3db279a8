"""Path pieces for TFL: a curve from mission items, the along-path speed plan, the end hold.

A ``PathRun`` (a run of spline waypoints, or a USER_1 circle) becomes a ``PathPiece``:

- the curve (``mission.paths.WaypointSpline`` through the run, closed when its last point
  returns to the first; or ``mission.paths.Circle``), arc length s from its start;
- a SPEED command in arc length (TFL eq. 19 with k₁ = 0): either the USER_2 segments as given
  (steps; 0 stops, negative reverses), or the cruise speed with a staircase ramp up and down
  so the nominal s(t) = ∫v dt ends exactly at the path's end;
- when the nominal motion reaches an end of an open path (or the profile runs out, or the laps
  of a closed one are done), a POINT command stabilising s_end (TFL eq. 19, point
  stabilisation), held for the run's hold time plus a 3 s settle (``MissionPlan.gate`` lets a commander wait for the vehicle there);
- the yaw command (USER_3 → TFL's TANGENT / FIXED / SINE in s).

Feasibility on a path is v²κ against the tilt limit (``mission.feasibility.max_path_speed``):
an over-fast profile is slowed (speeds × f, times ÷ f, so stops happen at the same s) and
noted. Times here are relative to the start of the piece.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mission.feasibility import Limits, max_path_speed
from mission.flat_reference import Vec3
from mission.mavlink_items import YawProfileKind
from mission.paths import (
    Circle,
    MotionCommand,
    MotionMode,
    PathReference,
    PiecewiseProfile,
    WaypointSpline,
    YawCommand,
    YawMode,
    frame,
    project,
)
from mission.paths.curves import Curve

_STEPS = 5  # staircase steps of a speed ramp
_SETTLE_S = 3.0  # POINT hold after the motion before the next piece starts (TFL lags the nominal s)
_MIN_SPEED_M_S = 0.1


@dataclass(frozen=True, slots=True, kw_only=True)
class PathRun:
    kind: str  # "spline" | "circle"
    points: tuple[Vec3, ...]  # spline: the waypoints; circle: the centre
    seqs: tuple[int, ...]
    hold_s: float = 0.0
    radius_m: float = 1.0
    clockwise: bool = True
    turns: float = 1.0
    start_bearing_rad: float = 0.0


class PathPiece:
    """One TFL piece; ``ref(t_local, start_t_s)`` gives the PathReference to fly."""

    def __init__(self, *, curve, length_m: float, speed: PiecewiseProfile, t_motion_s: float, s_end_m: float,
                 hold_s: float, yaw: YawCommand, reached: tuple[tuple[int, float, float], ...], notes: tuple[str, ...],
                 length_flown_m: float, peak_speed_m_s: float, curvature_max_per_m: float = 0.0) -> None:
        self.curve = curve
        self.length_m = length_m
        self.speed = speed
        self.t_motion_s = t_motion_s
        self.s_end_m = s_end_m
        self.duration_s = t_motion_s + hold_s + _SETTLE_S
        self.yaw = yaw
        self.reached = tuple((seq, t) for seq, t, _s in reached)  # (seq, nominal time), in time order
        self.knots_s = tuple((seq, s) for seq, _t, s in reached)  # (seq, arc length of its knot)
        self.notes = notes
        self.length_flown_m = length_flown_m
        self.peak_speed_m_s = peak_speed_m_s
        self.curvature_max_per_m = curvature_max_per_m
        self.start_pos_ned_m = curve.derivs(curve.param_at_arc(0.0), 0)[0]
        self.end_pos_ned_m = curve.derivs(curve.param_at_arc(s_end_m), 0)[0]
        self.start_yaw_rad = yaw_at(curve, yaw, 0.0)
        self.end_yaw_rad = yaw_at(curve, yaw, s_end_m)
        self._cache: dict[tuple[bool, float], PathReference] = {}

    def _make(self, point: bool, start_t_s: float) -> PathReference:
        key = (point, start_t_s)
        ref = self._cache.get(key)
        if ref is None:
            motion = (MotionCommand(mode=MotionMode.POINT, target_s_m=self.s_end_m) if point
                      else MotionCommand(mode=MotionMode.SPEED, speed=self.speed))
            ref = PathReference(path=self.curve, motion=motion, yaw=self.yaw, start_t_s=start_t_s)
            if len(self._cache) > 8:
                self._cache.clear()
            self._cache[key] = ref
        return ref

    def ref(self, t_local_s: float, start_t_s: float) -> PathReference:
        return self._make(t_local_s >= self.t_motion_s, start_t_s)

    def final_ref(self, start_t_s: float) -> PathReference:
        return self._make(True, start_t_s)


def yaw_at(curve, yaw: YawCommand, s_m: float) -> float:
    """The heading the yaw command asks for at arc length ``s_m``."""
    if yaw.mode is YawMode.TANGENT:
        t, _, _ = frame(curve.derivs(curve.param_at_arc(s_m), 1)[1])
        return math.atan2(t[1], t[0]) + yaw.yaw_rad
    return yaw.profile(s_m)[0]


def yaw_command(profile: tuple[int, float, float, float] | None) -> YawCommand:
    if profile is None:
        return YawCommand(mode=YawMode.TANGENT, yaw_rad=0.0)
    kind, p2, p3, p4 = profile
    if kind == YawProfileKind.CONSTANT:
        return YawCommand(mode=YawMode.FIXED, yaw_rad=math.radians(p2))
    if kind == YawProfileKind.SINE:
        return YawCommand(mode=YawMode.SINE, yaw_rad=math.radians(p2), amplitude_rad=math.radians(p3),
                          wavenumber_rad_m=p4)
    return YawCommand(mode=YawMode.TANGENT, yaw_rad=math.radians(p2))


def cruise_segments(length_m: float, v: float, acc: float) -> list[tuple[float, float]]:
    """(speed, duration) steps: ramp up, cruise, ramp down, covering exactly ``length_m``."""
    ramp = max(1.0, v / acc)
    if v * ramp > length_m:  # too short to reach v: lower it so the ramps alone cover the length
        v = math.sqrt(length_m * acc) if length_m * acc >= acc * acc else length_m
        ramp = max(1.0, v / acc)
    step = ramp / _STEPS
    segs = [(v * k / _STEPS, step) for k in range(1, _STEPS + 1)]
    # the up-ramp covers 0.6·v·ramp, the down-ramp 0.4·v·ramp: the cruise fills the rest
    cruise = (length_m - v * ramp) / v
    segs[-1] = (v, step + cruise)
    segs += [(v * (_STEPS - k) / _STEPS, step) for k in range(1, _STEPS)]
    return segs


def _integrate(segs: list[tuple[float, float | None]], closed: bool, length_m: float, laps: float) -> tuple[float, float]:
    """Nominal (t_end, s_end) of the piecewise-constant speed profile on the path."""
    t = s = 0.0
    lo, hi = (-laps * length_m, laps * length_m) if closed else (0.0, length_m)
    for v, d in segs:
        if (v > 0.0 and s >= hi - 1e-9) or (v < 0.0 and s <= lo + 1e-9):
            return t, s  # already at the end in that direction
        if d is None:  # open-ended: until an end
            if v == 0.0:
                return t, s
            d = ((hi - s) / v) if v > 0 else ((lo - s) / v)
        s_next = s + v * d
        if s_next > hi or s_next < lo:
            d_hit = ((hi - s) / v) if s_next > hi else ((lo - s) / v)
            return t + d_hit, hi if s_next > hi else lo
        t, s = t + d, s_next
    return t, s


def _first_time_at(segs: list[tuple[float, float | None]], target: float, t_end: float) -> float | None:
    t = s = 0.0
    for v, d in segs:
        d = t_end - t if d is None else min(d, t_end - t)
        if d <= 0.0:
            break
        if v != 0.0 and min(s, s + v * d) - 1e-6 <= target <= max(s, s + v * d) + 1e-6:
            return t + (target - s) / v
        t, s = t + d, s + v * d
    return None


def build_path_piece(run: PathRun, *, speed_m_s: float, profile: tuple[tuple[float, float | None], ...],
                     yaw_profile: tuple[int, float, float, float] | None, lim: Limits, acc_m_s2: float) -> PathPiece:
    """Curve, speed plan, end hold and feasibility for one run (raises ValueError when impossible)."""
    notes: list[str] = []
    curve: Curve
    if run.kind == "circle":
        curve = Circle(center_ned_m=run.points[0], radius_m=run.radius_m, clockwise=run.clockwise,
                       start_angle_rad=run.start_bearing_rad)
        closed, length, laps, kappa = True, curve.length_m, run.turns, 1.0 / run.radius_m
        marks: list[tuple[int, float]] = []
    else:
        pts = list(run.points)
        if len(pts) < 2:
            raise ValueError("a spline path needs at least two waypoints")
        closed = len(pts) >= 4 and math.dist(pts[0], pts[-1]) < 0.01
        curve = WaypointSpline(waypoints_ned_m=tuple(pts[:-1] if closed else pts), closed=closed)
        length, laps = curve.length_m, 1.0
        kappa = _max_curvature(curve, length)
        marks = _waypoint_marks(curve, pts, run.seqs, closed, length)
    segs: list[tuple[float, float | None]] = list(profile) if profile else list(cruise_segments(laps * length, speed_m_s, acc_m_s2))
    v_peak = max(abs(v) for v, _ in segs)
    v_allow = max_path_speed(kappa, lim)
    if v_peak > v_allow:
        if v_allow < _MIN_SPEED_M_S:
            raise ValueError(f"path curvature {kappa:.2f}/m needs speed < {v_allow:.2f} m/s")
        f = v_allow / v_peak
        segs = [(v * f, None if d is None else d / f) for v, d in segs]
        notes.append(f"path speed {v_peak:.2f} m/s too fast for curvature {kappa:.3f}/m (v²κ vs tilt): "
                     f"slowed to {v_allow:.2f} m/s")
        v_peak = v_allow
    t_end, s_end = _integrate(segs, closed, length, laps)
    breaks, values, t = [], [], 0.0
    for v, d in segs:
        values.append(v)
        if d is None or t + d >= t_end:
            break
        t += d
        breaks.append(t)
    speed = PiecewiseProfile(breaks_s=tuple(breaks), values=tuple(values))
    reached = []  # (seq, nominal time, arc length of the knot)
    for seq, s_mark in marks:
        tm = _first_time_at(segs, s_mark, t_end)
        reached.append((seq, tm if tm is not None else t_end, s_mark))
    if run.kind == "circle":
        reached.append((run.seqs[0], t_end, s_end))
    flown = _distance(segs, t_end)
    return PathPiece(curve=curve, length_m=length, speed=speed, t_motion_s=t_end, s_end_m=s_end, hold_s=run.hold_s,
                     yaw=yaw_command(yaw_profile), reached=tuple(sorted(reached, key=lambda r: r[1])),
                     notes=tuple(notes), length_flown_m=flown, peak_speed_m_s=v_peak,
                     curvature_max_per_m=kappa)


def _distance(segs: list[tuple[float, float | None]], t_end: float) -> float:
    t = dist = 0.0
    for v, d in segs:
        d = t_end - t if d is None else min(d, t_end - t)
        if d <= 0.0:
            break
        dist += abs(v) * d
        t += d
    return dist


def _max_curvature(curve, length: float, n: int = 1500) -> float:
    """κ = |σ′ × σ″| / |σ′|³ sampled in the native parameter (κ does not depend on it)."""
    lo, hi = curve.param_range
    if not (math.isfinite(lo) and math.isfinite(hi)):
        lo, hi = curve.param_at_arc(0.0), curve.param_at_arc(length)
    kmax = 0.0
    for k in range(n + 1):
        lam = lo + (hi - lo) * k / n
        _, d1, d2 = curve.derivs(lam, 2)
        cx = d1[1] * d2[2] - d1[2] * d2[1]
        cy = d1[2] * d2[0] - d1[0] * d2[2]
        cz = d1[0] * d2[1] - d1[1] * d2[0]
        s1 = math.sqrt(d1[0] ** 2 + d1[1] ** 2 + d1[2] ** 2)
        kmax = max(kmax, math.sqrt(cx * cx + cy * cy + cz * cz) / s1**3)
    return kmax


def _waypoint_marks(curve, pts: list[Vec3], seqs: tuple[int, ...], closed: bool, length: float) -> list[tuple[int, float]]:
    """Arc length of each waypoint along the curve (projection, warm-started in order)."""
    marks, lam = [], curve.param_at_arc(0.0)
    for k, (p, seq) in enumerate(zip(pts, seqs)):
        if k == 0:
            marks.append((seq, 0.0))
            continue
        if closed and k == len(pts) - 1:
            marks.append((seq, length))
            continue
        pr = project(curve, p, guess=lam)
        lam = pr.lam
        marks.append((seq, curve.arc_length(lam)))
    return marks
