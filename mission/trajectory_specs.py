"""Scenario ``reference:`` mappings → analytic trajectories (``mission.analytic_trajectories``),
checked key by key; errors name the key path.

Kinds (``kind:``):

``hover``     hold a point.
``step``      hold ``start_ned_m`` until ``t_step_s``, then the target: a setpoint that
              jumps (derivatives zero); for baseline step responses, not for GPI.
``circle``    horizontal circle; ``helix`` the same climbing at ``climb_m_s``.
``figure8``   a Lissajous figure eight (1:2) in the horizontal plane.
``waypoints`` rest-to-rest degree-9 polynomial segments through waypoints: every
              derivative up to the 4th is zero at each waypoint, so the pieces join C⁴
              (C⁹ in fact). Pass-through minimum-snap is MISSION's ``mission.trajectory``.
``sequence``  ``segments: [spec, …]`` played one after the other (each but the last needs a
              finite duration); the joins are checked: position, its derivatives to snap and
              yaw must agree, so a sequence is as smooth as its pieces (e.g. a waypoint climb
              from the ground into a ramped helix: a take-off into the helix).

Yaw (``yaw:``) is a number in radians (fixed) or ``heading`` (the direction of travel).
``circle``, ``helix`` and ``figure8`` take ``ramp_s`` (the rates rise from rest along the
smoothstep). Every kind takes ``delay_s``: hold the starting sample that long.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Mapping
from dataclasses import dataclass

from mission.analytic_trajectories import Delayed, FigureEight, Helix, Hover, Sequence, Step, Waypoints
from mission.flat_reference import FlatReference, Trajectory, Vec3
from mission.primitives import SMOOTHSTEP9_PEAK_RATE
from qsconfig import SchemaError, from_mapping


def _join_mismatch(a: FlatReference, b: FlatReference) -> str | None:
    pairs = (("position", a.pos_ned_m, b.pos_ned_m), ("velocity", a.vel_ned_m_s, b.vel_ned_m_s),
             ("acceleration", a.acc_ned_m_s2, b.acc_ned_m_s2), ("jerk", a.jerk_ned_m_s3, b.jerk_ned_m_s3),
             ("snap", a.snap_ned_m_s4, b.snap_ned_m_s4))
    for name, u, v in pairs:
        if max(abs(x - y) for x, y in zip(u, v)) > 1e-6:
            return f"{name} jumps from {tuple(round(x, 6) for x in u)} to {tuple(round(x, 6) for x in v)}"
    dyaw = (a.yaw_rad - b.yaw_rad + math.pi) % (2 * math.pi) - math.pi
    if abs(dyaw) > 1e-6 or abs(a.yaw_rate_rad_s - b.yaw_rate_rad_s) > 1e-6 or abs(a.yaw_acc_rad_s2 - b.yaw_acc_rad_s2) > 1e-6:
        return f"yaw jumps from ({a.yaw_rad:.6g}, {a.yaw_rate_rad_s:.6g}) to ({b.yaw_rad:.6g}, {b.yaw_rate_rad_s:.6g})"
    return None


def _sequence(spec: Mapping[str, object], path: str) -> Sequence:
    unknown = sorted(set(spec) - {"kind", "segments"})
    if unknown:
        raise SchemaError(f"{path}.{unknown[0]}", "unknown key (allowed: kind, segments)")
    segs = spec.get("segments")
    if not isinstance(segs, (list, tuple)) or len(segs) == 0:
        raise SchemaError(f"{path}.segments", "must be a non-empty list of reference specs")
    pieces: list[Trajectory] = []
    starts: list[float] = []
    t = 0.0
    for i, seg in enumerate(segs):
        sub = f"{path}.segments[{i}]"
        if isinstance(seg, Mapping) and seg.get("kind") == "sequence":
            raise SchemaError(f"{sub}.kind", "a sequence cannot nest another sequence")
        piece = trajectory_from_spec(seg, sub)
        if pieces:
            prev = pieces[-1]
            if not math.isfinite(prev.duration_s):
                raise SchemaError(f"{path}.segments[{i - 1}]", "never ends (give it a duration_s) but is not the last segment")
            why = _join_mismatch(prev.sample(prev.duration_s), piece.sample(0.0))
            if why is not None:
                raise SchemaError(sub, f"does not join the previous segment smoothly: {why}")
        pieces.append(piece)
        starts.append(t)
        t += piece.duration_s
    return Sequence(pieces=tuple(pieces), starts_s=tuple(starts))


class Kind(enum.Enum):
    HOVER = "hover"
    STEP = "step"
    CIRCLE = "circle"
    HELIX = "helix"
    FIGURE8 = "figure8"
    WAYPOINTS = "waypoints"
    SEQUENCE = "sequence"


def _positive(name: str, v: float) -> None:
    if not v > 0.0:
        raise ValueError(f"{name} must be > 0, got {v}")


@dataclass(frozen=True, slots=True, kw_only=True)
class _HoverSpec:
    kind: str
    pos_ned_m: Vec3
    yaw_rad: float = 0.0
    delay_s: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class _StepSpec:
    kind: str
    start_ned_m: Vec3
    target_ned_m: Vec3
    t_step_s: float = 1.0
    yaw_rad: float = 0.0
    delay_s: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class _HelixSpec:
    kind: str
    center_ned_m: Vec3
    radius_m: float
    omega_rad_s: float
    climb_m_s: float = 0.0
    phase0_rad: float = 0.0
    ramp_s: float = 0.0
    yaw: float | str = "heading"
    duration_s: float | None = None
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        _positive("radius_m", self.radius_m)
        if self.omega_rad_s == 0.0:
            raise ValueError("omega_rad_s must not be 0")
        if self.ramp_s < 0.0:
            raise ValueError("ramp_s must be ≥ 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class _Figure8Spec:
    kind: str
    center_ned_m: Vec3
    half_length_m: float
    width_m: float
    omega_rad_s: float
    ramp_s: float = 0.0
    yaw: float | str = "heading"
    duration_s: float | None = None
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        if self.ramp_s < 0.0:
            raise ValueError("ramp_s must be ≥ 0")
        _positive("half_length_m", self.half_length_m)
        _positive("width_m", self.width_m)
        _positive("omega_rad_s", self.omega_rad_s)


@dataclass(frozen=True, slots=True, kw_only=True)
class _WaypointsSpec:
    kind: str
    points_ned_m: tuple[Vec3, ...]
    speed_m_s: float | None = None  # segment time = peak-speed-limited rest-to-rest
    segment_s: tuple[float, ...] | None = None
    yaw_rad: float = 0.0
    yaws_rad: tuple[float, ...] | None = None
    delay_s: float = 0.0

    def __post_init__(self) -> None:
        n = len(self.points_ned_m)
        if n < 2:
            raise ValueError("points_ned_m needs at least 2 points")
        if (self.speed_m_s is None) == (self.segment_s is None):
            raise ValueError("give exactly one of speed_m_s and segment_s")
        if self.speed_m_s is not None:
            _positive("speed_m_s", self.speed_m_s)
        if self.segment_s is not None:
            if len(self.segment_s) != n - 1:
                raise ValueError(f"segment_s needs {n - 1} durations, got {len(self.segment_s)}")
            for d in self.segment_s:
                _positive("segment_s", d)
        if self.yaws_rad is not None and len(self.yaws_rad) != n:
            raise ValueError(f"yaws_rad needs {n} angles, got {len(self.yaws_rad)}")


def _yaw_option(value: float | str, path: str) -> float | None:
    if isinstance(value, str):
        if value != "heading":
            raise SchemaError(f"{path}.yaw", f"must be a number (rad) or 'heading', got {value!r}")
        return None
    return float(value)


def trajectory_from_spec(spec: Mapping[str, object], path: str = "reference") -> Trajectory:
    """Build a trajectory from a scenario's ``reference:`` mapping; errors name the key path."""
    if not isinstance(spec, Mapping):
        raise SchemaError(path, f"must be a mapping, got {type(spec).__name__}")
    if "kind" not in spec:
        raise SchemaError(f"{path}.kind", "is required")
    try:
        kind = Kind(spec["kind"])
    except ValueError:
        allowed = ", ".join(repr(k.value) for k in Kind)
        raise SchemaError(f"{path}.kind", f"must be one of {allowed}, got {spec['kind']!r}") from None
    traj: Trajectory
    if kind is Kind.SEQUENCE:
        return _sequence(spec, path)
    if kind is Kind.HOVER:
        h = from_mapping(_HoverSpec, spec, path)
        traj, delay = Hover(pos_ned_m=h.pos_ned_m, yaw_rad=h.yaw_rad), h.delay_s
    elif kind is Kind.STEP:
        st = from_mapping(_StepSpec, spec, path)
        traj = Step(start_ned_m=st.start_ned_m, target_ned_m=st.target_ned_m, t_step_s=st.t_step_s, yaw_rad=st.yaw_rad)
        delay = st.delay_s
    elif kind in (Kind.CIRCLE, Kind.HELIX):
        hx = from_mapping(_HelixSpec, spec, path)
        if kind is Kind.CIRCLE and hx.climb_m_s != 0.0:
            raise SchemaError(f"{path}.climb_m_s", "a circle does not climb (use kind: helix)")
        traj = Helix(
            center_ned_m=hx.center_ned_m, radius_m=hx.radius_m, omega_rad_s=hx.omega_rad_s,
            climb_m_s=hx.climb_m_s, phase0_rad=hx.phase0_rad, ramp_s=hx.ramp_s,
            yaw_rad=_yaw_option(hx.yaw, path), duration=math.inf if hx.duration_s is None else hx.duration_s,
        )
        delay = hx.delay_s
    elif kind is Kind.FIGURE8:
        f8 = from_mapping(_Figure8Spec, spec, path)
        traj = FigureEight(
            center_ned_m=f8.center_ned_m, half_length_m=f8.half_length_m, width_m=f8.width_m,
            omega_rad_s=f8.omega_rad_s, ramp_s=f8.ramp_s, yaw_rad=_yaw_option(f8.yaw, path),
            duration=math.inf if f8.duration_s is None else f8.duration_s,
        )
        delay = f8.delay_s
    else:
        wp = from_mapping(_WaypointsSpec, spec, path)
        if wp.segment_s is not None:
            seg = wp.segment_s
        else:
            assert wp.speed_m_s is not None
            seg = tuple(
                max(SMOOTHSTEP9_PEAK_RATE * math.dist(a, b) / wp.speed_m_s, 1e-3)
                for a, b in zip(wp.points_ned_m[:-1], wp.points_ned_m[1:])
            )
        traj = Waypoints(points_ned_m=wp.points_ned_m, segment_s=seg, yaw_rad=wp.yaw_rad, yaws_rad=wp.yaws_rad)
        delay = wp.delay_s
    if delay < 0.0:
        raise SchemaError(f"{path}.delay_s", "must be ≥ 0")
    return Delayed(inner=traj, delay_s=delay) if delay > 0.0 else traj
