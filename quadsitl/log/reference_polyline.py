"""The whole reference as a polyline (NED metres), for the 3-D views: what the vehicle was
asked to fly, drawn once, rather than only the points it steered to sample by sample.

Works from what an observer sees: the runtime's setpoint source (``es.source``, with a
``trajectory`` for time-parameterised references) or the current setpoint's ``ref`` (a
``mission.paths.path_reference.PathReference``, whose ``path`` is a curve with ``param_range``
and ``derivs``). A long path is cut to the part the vehicle can reach in ``horizon_s`` at the
largest commanded speed (the TFL paper's quartic runs 120 m off the flown stretch).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

PARAM_LIMIT = 1.0e3  # where a curve's parameter range is unbounded (lines), sample ±this


def trajectory_polyline(trajectory: Any, *, horizon_s: float, n: int = 800) -> np.ndarray:
    duration = getattr(trajectory, "duration_s", math.inf)
    t_end = min(duration if math.isfinite(duration) else horizon_s, horizon_s)
    ts = np.linspace(0.0, max(t_end, 0.0), n)
    return np.asarray([trajectory.sample(float(t)).pos_ned_m for t in ts], dtype=np.float64)


def _arc_window_m(path_ref: Any, horizon_s: float) -> tuple[float, float]:
    """Least and greatest arc length, relative to the start, that the motion command reaches
    in ``horizon_s``: the extremes of ∫v_ref dt for a speed profile (piecewise linear, so at
    the breaks); ±2 m/s × horizon for point and acceleration commands."""
    speed = getattr(getattr(path_ref, "motion", None), "speed", None)
    breaks = tuple(getattr(speed, "breaks_s", ()))
    values = tuple(getattr(speed, "values", ()))
    mode = getattr(getattr(getattr(path_ref, "motion", None), "mode", None), "value", "speed")
    if mode != "speed" or len(values) != len(breaks) + 1:
        return -2.0 * horizon_s, 2.0 * horizon_s
    edges = (0.0, *(min(max(b, 0.0), horizon_s) for b in breaks), horizon_s)
    s, lo, hi = 0.0, 0.0, 0.0
    for v, a, b in zip(values, edges[:-1], edges[1:], strict=True):
        s += v * (b - a)
        lo, hi = min(lo, s), max(hi, s)
    return lo, hi


def path_polyline(
    path_ref: Any, *, start_pos_ned_m: Any, horizon_s: float, n: int = 4000
) -> np.ndarray:
    curve = path_ref.path
    lo, hi = curve.param_range
    lo, hi = max(lo, -PARAM_LIMIT), min(hi, PARAM_LIMIT)
    lams = np.linspace(lo, hi, n)
    pts = np.asarray([curve.derivs(float(lam), 0)[0] for lam in lams], dtype=np.float64)
    # arc length along the polyline, measured from the point nearest the start
    seg = np.linalg.norm(np.diff(pts, axis=0), axis=1)
    s = np.concatenate([[0.0], np.cumsum(seg)])
    k0 = int(np.argmin(np.linalg.norm(pts - np.asarray(start_pos_ned_m, dtype=np.float64), axis=1)))
    lo_s, hi_s = _arc_window_m(path_ref, horizon_s)
    margin = 0.15 * (hi_s - lo_s) + 2.0  # the vehicle starts off the path and overshoots
    keep = (s >= s[k0] + lo_s - margin) & (s <= s[k0] + hi_s + margin)
    return pts[keep]


def reference_polyline(es: Any, *, horizon_s: float = 120.0) -> np.ndarray | None:
    """The reference the runtime is flying, as an (m, 3) NED polyline, or None if unknown."""
    try:
        traj = getattr(getattr(es, "source", None), "trajectory", None)
        if traj is not None and hasattr(traj, "sample"):
            return trajectory_polyline(traj, horizon_s=horizon_s)
        ref = getattr(getattr(es, "last_setpoint", None), "ref", None)
        if ref is not None and hasattr(getattr(ref, "path", None), "derivs"):
            return path_polyline(ref, start_pos_ned_m=es.truth.pos_ned_m, horizon_s=horizon_s)
    except (ArithmeticError, ValueError, TypeError, AttributeError):
        return None  # a reference we cannot sample is drawn sample by sample only
    return None
