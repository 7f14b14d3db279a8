"""Paths: regular curves with projection and a motion command along them (TFL's reference).

Public API (MISSION builds paths from mission items through this; all NED metres):

Curves (``mission.paths.curves``, ``mission.paths.spline``), each with
``derivs(λ, order≤5)``, ``arc_length(λ)``, ``param_at_arc(s)``, ``closed``, ``period``,
``param_range``, ``length_m``, ``seeds(p)``:

    Line(origin_ned_m=(0, 0, -2), direction_ned=(1, 0, 0))           # λ = arc length
    Circle(center_ned_m=(0, 0, -2), radius_m=5)                       # closed, λ = arc length
    Helix(center_ned_m=..., radius_m=5, climb_per_turn_m=2)           # open, λ = arc length
    PolyGraph(coeffs=(a0, a1, a2, a3, a4), z_m=-3)                    # TFL paper; λ = x
    WaypointSpline(waypoints_ned_m=((0,0,-2), (10,0,-2), ...), closed=False)   # degree 7, C⁶

Projection (``mission.paths.projection``): ``project(curve, p, guess=None, tube_radius_m=inf)
-> Projection(lam, dist_m, g_lam, in_tube, beyond_end, reason)``; pass the previous λ as
``guess`` (warm start, unwrapped on closed curves).

Transverse frame (``mission.paths.frame``): ``frame(d1)`` gives the unit tangent t, the
horizontal right normal n₁ = (e_down × t)/|…| and n₂ = t × n₁ (≈ down) — built from the
tangent and the vertical, not Frenet (the paper's quartic has inflection points).

Reference (``mission.paths.path_reference``): ``PathReference(path, motion=MotionCommand(mode=
MotionMode.SPEED, speed=PiecewiseProfile(breaks_s=(20, 40), values=(1, 0, -1))),
yaw=YawCommand(mode=YawMode.SINE))``; from a scenario mapping with
``path_reference_from_spec(spec)``:

    reference:
      kind: path
      path: {kind: poly_graph, coeffs: [0, -0.6, 0.11, -0.006, 0.0001], z_m: -3}
      motion: {mode: speed, speed_m_s: [1, 0, -1], breaks_s: [20, 40]}   # or point / accel
      yaw: {mode: sine, amplitude_rad: 1, wavenumber_rad_m: 1}           # or fixed / tangent
"""

from __future__ import annotations

from mission.paths.curves import Circle, Helix, Line, PathError, PolyGraph, Vec3
from mission.paths.frame import frame
from mission.paths.path_reference import (
    MotionCommand,
    MotionMode,
    PathReference,
    PiecewiseProfile,
    YawCommand,
    YawMode,
    path_from_spec,
    path_reference_from_spec,
)
from mission.paths.projection import Projection, project
from mission.paths.spline import WaypointSpline

__all__ = [
    "Circle", "Helix", "Line", "MotionCommand", "MotionMode", "PathError", "PathReference",
    "PiecewiseProfile", "PolyGraph", "Projection", "Vec3", "WaypointSpline", "YawCommand",
    "YawMode", "frame", "path_from_spec", "path_reference_from_spec", "project",
]
