"""``PathReference``: a path plus what to do along it (TFL paper, PF3) — TFL's ``ref``.

Along-path motion (eq. 19 of the paper), in *arc length* s (metres) from the path's
native-parameter origin (``curve.arc_length``):

- ``POINT``: stabilise s → ``target_s_m``;
- ``SPEED``: track ṡ → v_ref(t) from a piecewise-constant profile (0 stops, < 0 reverses);
- ``ACCEL``: track s̈ → a_ref(t) from a piecewise-constant profile.

Yaw (eq. 20, in the constraint form π₂ = ψ − f(s)): ``FIXED`` (f = yaw_rad), ``SINE``
(f(s) = offset + amplitude·sin(k·s + phase); the paper's ψ_ref = sin λ is amplitude 1, k 1),
``TANGENT`` (f = heading of the path tangent + offset, so the nose looks along the path).

Times: profile time is ``t_s − start_t_s`` where t_s is simulated seconds since boot.
"""

from __future__ import annotations

import bisect
import dataclasses
import enum
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass

from mission.paths.curves import Circle, Curve, Helix, Line, PathError, PolyGraph, Vec3
from mission.paths.kernel import yaw_profile
from mission.paths.spline import WaypointSpline
from qsconfig import SchemaError, from_mapping


class MotionMode(enum.Enum):
    POINT = "point"
    SPEED = "speed"
    ACCEL = "accel"


class YawMode(enum.Enum):
    FIXED = "fixed"
    SINE = "sine"
    TANGENT = "tangent"


@dataclass(frozen=True, slots=True, kw_only=True)
class PiecewiseProfile:
    """``values[i]`` holds for ``breaks_s[i-1] ≤ t < breaks_s[i]`` (len(values) = len(breaks)+1).

    Example, the paper's speed profile: ``PiecewiseProfile(breaks_s=(20, 40), values=(1, 0, -1))``.
    """

    breaks_s: tuple[float, ...] = ()
    values: tuple[float, ...] = (0.0,)

    def __post_init__(self) -> None:
        if len(self.values) != len(self.breaks_s) + 1:
            raise ValueError("values must have one more element than breaks_s")
        if any(b2 <= b1 for b1, b2 in zip(self.breaks_s, self.breaks_s[1:])):
            raise ValueError("breaks_s must be strictly increasing")

    def at(self, t_s: float) -> float:
        return self.values[bisect.bisect_right(self.breaks_s, t_s)]


@dataclass(frozen=True, slots=True, kw_only=True)
class MotionCommand:
    mode: MotionMode = MotionMode.SPEED
    target_s_m: float = 0.0  # POINT
    speed: PiecewiseProfile = PiecewiseProfile()  # SPEED, m/s
    accel: PiecewiseProfile = PiecewiseProfile()  # ACCEL, m/s²


@dataclass(frozen=True, slots=True, kw_only=True)
class YawCommand:
    mode: YawMode = YawMode.FIXED
    yaw_rad: float = 0.0  # FIXED: the heading; SINE and TANGENT: an offset added
    amplitude_rad: float = 1.0  # SINE
    wavenumber_rad_m: float = 1.0  # SINE
    phase_rad: float = 0.0  # SINE

    def profile(self, s_m: float) -> tuple[float, float, float]:
        """f(s), f′(s), f″(s) for FIXED and SINE (TANGENT is computed from the path)."""
        return yaw_profile(1 if self.mode is YawMode.SINE else 0, self.yaw_rad, self.amplitude_rad,
                           self.wavenumber_rad_m, self.phase_rad, s_m)


@dataclass(frozen=True, slots=True, kw_only=True)
class PathReference:
    """What TFL's ``step`` receives as ``ref``: the curve, the motion along it, the yaw."""

    path: Curve  # a curve from mission.paths.curves / spline
    motion: MotionCommand = MotionCommand()
    yaw: YawCommand = YawCommand()
    start_t_s: float = 0.0

    def motion_at(self, t_s: float) -> tuple[MotionMode, float]:
        """(mode, value): value is target s (POINT), v_ref (SPEED) or a_ref (ACCEL)."""
        m = self.motion
        tau = t_s - self.start_t_s
        if m.mode is MotionMode.POINT:
            return m.mode, m.target_s_m
        if m.mode is MotionMode.SPEED:
            return m.mode, m.speed.at(tau)
        return m.mode, m.accel.at(tau)


# ---------------------------------------------------------------- scenario specs


@dataclass(frozen=True, slots=True, kw_only=True)
class LineSpec:
    origin_ned_m: tuple[float, float, float]
    direction_ned: tuple[float, float, float]


@dataclass(frozen=True, slots=True, kw_only=True)
class CircleSpec:
    center_ned_m: tuple[float, float, float]
    radius_m: float
    clockwise: bool = True
    start_angle_rad: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class HelixSpec:
    center_ned_m: tuple[float, float, float]
    radius_m: float
    climb_per_turn_m: float
    clockwise: bool = True
    start_angle_rad: float = 0.0


@dataclass(frozen=True, slots=True, kw_only=True)
class PolyGraphSpec:
    coeffs: tuple[float, ...]  # a0, a1, ... (lowest order first)
    z_m: float  # NED (the paper's 3 m up is -3)
    x_range_m: tuple[float, float] = (-50.0, 50.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class SplineSpec:
    waypoints_ned_m: tuple[tuple[float, float, float], ...]
    closed: bool = False


@dataclass(frozen=True, slots=True, kw_only=True)
class MotionSpec:
    mode: MotionMode = MotionMode.SPEED
    target_s_m: float = 0.0
    speed_m_s: tuple[float, ...] = (0.0,)
    accel_m_s2: tuple[float, ...] = (0.0,)
    breaks_s: tuple[float, ...] = ()


_PATHS: dict[str, tuple[type, Callable[..., object]]] = {
    "line": (LineSpec, Line),
    "circle": (CircleSpec, Circle),
    "helix": (HelixSpec, Helix),
    "poly_graph": (PolyGraphSpec, PolyGraph),
    "spline": (SplineSpec, WaypointSpline),
}


def path_from_spec(spec: Mapping, key_path: str = "path"):
    """Build a curve from ``{kind: line|circle|helix|poly_graph|spline, ...}``."""
    if not isinstance(spec, Mapping):
        raise SchemaError(key_path, "must be a mapping")
    kind = spec.get("kind")
    if kind not in _PATHS:
        raise SchemaError(f"{key_path}.kind", f"must be one of {', '.join(map(repr, _PATHS))}, got {kind!r}")
    spec_cls, build = _PATHS[kind]
    fields: object = from_mapping(spec_cls, {k: v for k, v in spec.items() if k != "kind"}, key_path)
    kwargs = {f.name: getattr(fields, f.name) for f in dataclasses.fields(spec_cls)}
    try:
        return build(**kwargs)
    except PathError as exc:
        raise SchemaError(key_path, str(exc)) from None


def _motion(spec: Mapping, key_path: str) -> MotionCommand:
    m = from_mapping(MotionSpec, spec, key_path)
    try:
        if m.mode is MotionMode.SPEED:
            return MotionCommand(mode=m.mode, speed=PiecewiseProfile(breaks_s=m.breaks_s, values=m.speed_m_s))
        if m.mode is MotionMode.ACCEL:
            return MotionCommand(mode=m.mode, accel=PiecewiseProfile(breaks_s=m.breaks_s, values=m.accel_m_s2))
    except ValueError as exc:
        raise SchemaError(key_path, str(exc)) from None
    return MotionCommand(mode=m.mode, target_s_m=m.target_s_m)


def path_reference_from_spec(spec: Mapping, key_path: str = "reference") -> PathReference:
    """``{kind: path, path: {...}, motion: {...}, yaw: {...}, start_t_s: 0}`` → PathReference.

    Errors are ``SchemaError`` naming the key path (``reference.path.radius_m: ...``).
    """
    if not isinstance(spec, Mapping):
        raise SchemaError(key_path, "must be a mapping")
    allowed = {"kind", "path", "motion", "yaw", "start_t_s"}
    unknown = sorted(set(spec) - allowed)
    if unknown:
        raise SchemaError(f"{key_path}.{unknown[0]}", f"unknown key (allowed: {', '.join(sorted(allowed))})")
    if spec.get("kind", "path") != "path":
        raise SchemaError(f"{key_path}.kind", f"must be 'path', got {spec.get('kind')!r}")
    if "path" not in spec:
        raise SchemaError(f"{key_path}.path", "is required")
    path = path_from_spec(spec["path"], f"{key_path}.path")
    motion = _motion(spec.get("motion", {}), f"{key_path}.motion")
    yaw = from_mapping(YawCommand, spec.get("yaw", {}), f"{key_path}.yaw")
    start = spec.get("start_t_s", 0.0)
    if isinstance(start, bool) or not isinstance(start, (int, float)) or not math.isfinite(start):
        raise SchemaError(f"{key_path}.start_t_s", f"must be a finite number, got {start!r}")
    return PathReference(path=path, motion=motion, yaw=yaw, start_t_s=float(start))


__all__ = ["MotionCommand", "MotionMode", "PathReference", "PiecewiseProfile", "YawCommand",
           "YawMode", "path_from_spec", "path_reference_from_spec", "Vec3"]
