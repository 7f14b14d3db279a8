"""Seeded generators of envelope flights (``/work/shared/ENVELOPE.md``) for campaign files.

A generator turns its parameters and a ``numpy.random.Generator`` into a value for its key
path, extra top-level scenario keys to set with it, and the quantities to record as columns
(``<key>.<name>``). Everything it writes is an existing scenario form
(``mission.trajectory_specs`` kinds, ``mission.paths`` curves), so each sample stays a scenario that
``quadsitl fly`` flies. Frames NED, metres, seconds; degrees in files and columns only.

``vector``      ``{horizontal: [lo, hi], vertical: [lo, hi]}`` m/s: a horizontal magnitude
                in any direction plus a vertical part (steady wind, a gust's peak).
``dropout``     ``{sensor: position, start_s: [lo, hi], duration_s: [lo, hi]}``: a sensor
                fault mapping (the position fix lost for up to ``duration_s``).
``trajectory``  a reference for GPI and the PID (and the start state that goes with it):
                ``families`` among ``circle helix figure8 waypoints step velocity_step``;
                speeds ``speed_m_s``, tilt demand ``tilt_deg``; ``takeoff``: probability of
                starting on the ground and climbing into the family (C⁴ joins); sets
                ``reference``, ``start`` and ``metrics_after_s`` (the family's start plus
                ``settle_s``).
``path``        a path for TFL and the PID: ``families`` among ``spline_open spline_closed
                circle ellipse helix``; speed profile up to ``speed_m_s`` with stops and
                reversals (probabilities ``stop`` and ``reverse``), yaw ``tangent``, ``fixed``
                or ``sine``, a start up to ``offset_m`` off the path (in the air);
                ``takeoff`` as above, but 0 by default: the envelope's paths start in the
                air, and a path scenario has no climb of its own (in the daemon GPI takes off
                and TFL takes over; ``fly`` has no such hand-over, so neither TFL nor the PID's
                path follower leaves the ground for a path metres above it).

Missing from the scenario format and expressed here instead: an ellipse path is a closed C⁶
spline through 16 points of the ellipse; a velocity step is a circle or figure eight
without a ramp, held (``delay_s``) at its first point, so it is entered at full speed from a
hover.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from mission.primitives import SMOOTHSTEP9_PEAK_ACC, SMOOTHSTEP9_PEAK_RATE
from qsconfig import SchemaError, from_mapping

G_M_S2 = 9.80665
# Rest-to-rest degree-9 smoothstep (mission.primitives, as the waypoint kind flies it): a segment of
# length L at peak speed v lasts T = 2.461 L / v (peak rate s'(½) = 630/256) and asks for a peak
# acceleration of 9.372 L / T².
MIN_PATH_HEIGHT_M = 1.0  # a path's lowest point above the ground (a spline can dip below its points)
_TAKEOFF_HOLD_S = 2.0  # on the ground while the controller spools the rotors up
_TAKEOFF_CLIMB_S = 4.0
_YAW_RATE_MAX_RAD_S = math.radians(60.0)


@dataclass(frozen=True, slots=True)
class Generated:
    value: Any
    extra: dict[str, Any] = field(default_factory=dict)  # top-level scenario keys
    recorded: dict[str, Any] = field(default_factory=dict)


def _u(rng: np.random.Generator, lo_hi: tuple[float, float]) -> float:
    return float(rng.uniform(lo_hi[0], lo_hi[1]))


def _pair_ok(v: tuple[float, float], name: str, lo: float = -math.inf) -> None:
    if not (lo <= v[0] <= v[1]):
        raise ValueError(f"{name} must be [lo, hi] with {lo} ≤ lo ≤ hi, got {list(v)}")


# --------------------------------------------------------------------------- small ones


@dataclass(frozen=True, slots=True, kw_only=True)
class VectorParams:
    horizontal: tuple[float, float] = (0.0, 0.0)
    vertical: tuple[float, float] = (0.0, 0.0)

    def __post_init__(self) -> None:
        _pair_ok(self.horizontal, "horizontal", 0.0)
        _pair_ok(self.vertical, "vertical")


def _vector(p: VectorParams, rng: np.random.Generator) -> Generated:
    mag = _u(rng, p.horizontal)
    direction = float(rng.uniform(0.0, 2.0 * math.pi))
    vert = _u(rng, p.vertical)
    return Generated(
        value=[mag * math.cos(direction), mag * math.sin(direction), vert],
        recorded={"horizontal_m_s": mag, "direction_deg": math.degrees(direction), "vertical_m_s": vert},
    )


@dataclass(frozen=True, slots=True, kw_only=True)
class DropoutParams:
    sensor: str = "position"
    start_s: tuple[float, float] = (2.0, 10.0)
    duration_s: tuple[float, float] = (0.0, 1.0)

    def __post_init__(self) -> None:
        _pair_ok(self.start_s, "start_s", 0.0)
        _pair_ok(self.duration_s, "duration_s", 0.0)


def _dropout(p: DropoutParams, rng: np.random.Generator) -> Generated:
    start = _u(rng, p.start_s)
    dur = max(_u(rng, p.duration_s), 1e-3)  # a fault's end must follow its start
    return Generated(value={"kind": "sensor_dropout", "sensor": p.sensor, "start_s": start,
                            "end_s": start + dur},
                     recorded={"start_s": start, "duration_s": dur})


# --------------------------------------------------------------------------- trajectories

TRAJECTORY_FAMILIES = ("circle", "helix", "figure8", "waypoints", "step", "velocity_step")


@dataclass(frozen=True, slots=True, kw_only=True)
class TrajectoryParams:
    families: tuple[str, ...] = TRAJECTORY_FAMILIES
    takeoff: float = 0.3  # probability of a take-off from the ground into the family
    speed_m_s: tuple[float, float] = (0.5, 4.0)
    tilt_deg: tuple[float, float] = (3.0, 30.0)
    altitude_m: tuple[float, float] = (2.0, 6.0)
    extent_m: float = 20.0  # waypoints within this square, steps up to step_m
    n_points: tuple[int, int] = (3, 10)
    step_m: tuple[float, float] = (0.5, 5.0)
    climb_m_s: tuple[float, float] = (0.1, 1.0)  # helix
    yaw: tuple[str, ...] = ("heading", "fixed")
    ramp_s: float = 3.0  # smooth families ramp in from rest over this
    settle_s: float = 2.0

    def __post_init__(self) -> None:
        bad = [f for f in self.families if f not in TRAJECTORY_FAMILIES]
        if bad or not self.families:
            raise ValueError(f"families must be among {', '.join(TRAJECTORY_FAMILIES)}, got {list(self.families)}")
        if not 0.0 <= self.takeoff <= 1.0:
            raise ValueError("takeoff is a probability in [0, 1]")
        _pair_ok(self.speed_m_s, "speed_m_s", 0.05)
        _pair_ok(self.tilt_deg, "tilt_deg", 0.5)
        if self.tilt_deg[1] >= 60.0:
            raise ValueError("tilt_deg must stay below 60")
        _pair_ok(self.altitude_m, "altitude_m", 0.5)
        _pair_ok(self.step_m, "step_m", 0.0)
        _pair_ok(self.climb_m_s, "climb_m_s", 0.0)
        if not 3 <= self.n_points[0] <= self.n_points[1]:
            raise ValueError("n_points must be [lo, hi] with 3 ≤ lo ≤ hi")
        if any(y not in ("heading", "fixed") for y in self.yaw) or not self.yaw:
            raise ValueError("yaw must be among heading, fixed")


def _family_reference(p: TrajectoryParams, family: str, rng: np.random.Generator, rec: dict) -> dict:
    """The family's reference spec alone, starting at rest (or, velocity steps, at speed)."""
    alt = _u(rng, p.altitude_m)
    v = _u(rng, p.speed_m_s)
    tilt = math.radians(_u(rng, p.tilt_deg))
    a_max = G_M_S2 * math.tan(tilt)
    yaw_mode = str(p.yaw[int(rng.integers(len(p.yaw)))])
    fixed_yaw = float(rng.uniform(-math.pi, math.pi))
    yaw: Any = "heading" if yaw_mode == "heading" else fixed_yaw
    rec.update(yaw=yaw_mode, altitude_m=alt)
    sub = family
    if family == "velocity_step":
        sub = ("circle", "figure8")[int(rng.integers(2))]
        rec["entry"] = sub
    ramp = 0.0 if family == "velocity_step" else p.ramp_s
    if sub in ("circle", "helix"):
        r = min(max(v * v / a_max, 1.0), 15.0)
        sign = 1.0 if rng.uniform() < 0.5 else -1.0
        climb = _u(rng, p.climb_m_s) if sub == "helix" else 0.0
        rec.update(speed_m_s=v, tilt_deg=math.degrees(math.atan(v * v / r / G_M_S2)), size_m=r)
        spec = {"kind": sub, "center_ned_m": [0.0, 0.0, -alt], "radius_m": r,
                "omega_rad_s": sign * v / r, "phase0_rad": float(rng.uniform(0, 2 * math.pi)),
                "ramp_s": ramp, "yaw": yaw}
        if sub == "helix":
            spec["climb_m_s"] = climb
            rec["climb_m_s"] = climb
        return spec
    if sub == "figure8":
        rho = float(rng.uniform(0.5, 1.5))  # width / half length
        phis = np.linspace(0.0, math.pi, 91)
        k = float(np.max(np.hypot(np.sin(phis), 2.0 * rho * np.sin(2.0 * phis))))
        # speed peak w·a·√(1+ρ²) = v and acceleration peak w²·a·k = a_max give the size
        a = min(max(v * v * k / ((1.0 + rho * rho) * a_max), 1.5), 10.0)
        w = v / (a * math.sqrt(1.0 + rho * rho))
        rec.update(speed_m_s=v, tilt_deg=math.degrees(math.atan(w * w * a * k / G_M_S2)), size_m=a)
        return {"kind": "figure8", "center_ned_m": [0.0, 0.0, -alt], "half_length_m": a,
                "width_m": rho * a, "omega_rad_s": w, "ramp_s": ramp, "yaw": yaw}
    if sub == "step":
        d = rng.normal(size=3)
        d = d / max(float(np.linalg.norm(d)), 1e-9) * _u(rng, p.step_m)
        start = [0.0, 0.0, -alt]
        target = [float(d[0]), float(d[1]), min(-alt + float(d[2]), -1.0)]
        rec.update(step_m=math.dist(start, target))
        return {"kind": "step", "start_ned_m": start, "target_ned_m": target,
                "t_step_s": float(rng.uniform(1.0, 3.0)), "yaw_rad": fixed_yaw}
    return _waypoints(p, rng, alt, v, a_max, yaw_mode, fixed_yaw, rec)


def _waypoints(p: TrajectoryParams, rng: np.random.Generator, alt: float, v: float, a_max: float,
               yaw_mode: str, fixed_yaw: float, rec: dict) -> dict:
    n = int(rng.integers(p.n_points[0], p.n_points[1], endpoint=True))
    half = 0.5 * p.extent_m
    pts = [[0.0, 0.0, -alt]]
    while len(pts) < n:
        q = [float(rng.uniform(-half, half)), float(rng.uniform(-half, half)),
             -float(rng.uniform(*p.altitude_m))]
        if math.dist(q, pts[-1]) >= 1.5:
            pts.append(q)
    seg_min = min(math.dist(a, b) for a, b in zip(pts[:-1], pts[1:]))
    # the shortest segment sets the speed that keeps the acceleration (tilt) demand in bound
    v = min(v, SMOOTHSTEP9_PEAK_RATE * math.sqrt(a_max * seg_min / SMOOTHSTEP9_PEAK_ACC))
    seg_s = [SMOOTHSTEP9_PEAK_RATE * math.dist(a, b) / v for a, b in zip(pts[:-1], pts[1:])]
    acc = max(SMOOTHSTEP9_PEAK_ACC * math.dist(a, b) / t**2 for a, b, t in zip(pts[:-1], pts[1:], seg_s))
    rec.update(speed_m_s=v, tilt_deg=math.degrees(math.atan(acc / G_M_S2)), n_points=n,
               size_m=max(math.dist(pts[0], q) for q in pts))
    spec: dict[str, Any] = {"kind": "waypoints", "points_ned_m": pts, "segment_s": seg_s}
    if yaw_mode == "heading":  # its own profile: a yaw per waypoint, rate-limited
        yaws = [fixed_yaw]
        for t in seg_s:
            step = _YAW_RATE_MAX_RAD_S * t / SMOOTHSTEP9_PEAK_RATE
            yaws.append(yaws[-1] + float(rng.uniform(-1.0, 1.0)) * min(step, math.pi))
        spec["yaws_rad"] = yaws
        rec["yaw"] = "profile"
    else:
        spec["yaw_rad"] = fixed_yaw
    return spec


def _trajectory(p: TrajectoryParams, rng: np.random.Generator) -> Generated:
    from mission.trajectory_specs import trajectory_from_spec

    family = str(p.families[int(rng.integers(len(p.families)))])
    rec: dict[str, Any] = {"family": family}
    spec = _family_reference(p, family, rng, rec)
    takeoff = bool(rng.uniform() < p.takeoff)
    if family == "velocity_step":
        spec["delay_s"] = float(rng.uniform(0.5, 2.0))  # the hover it is entered from
    first = trajectory_from_spec(spec).sample(0.0)
    pos0, yaw0 = list(first.pos_ned_m), first.yaw_rad
    rec["takeoff"] = takeoff
    if takeoff:
        ground = [pos0[0], pos0[1], 0.0]
        climb = {"kind": "waypoints", "points_ned_m": [ground, pos0], "segment_s": [_TAKEOFF_CLIMB_S],
                 "yaw_rad": yaw0, "delay_s": _TAKEOFF_HOLD_S}
        reference = {"kind": "sequence", "segments": [climb, spec]}
        start, t0 = ground, _TAKEOFF_HOLD_S + _TAKEOFF_CLIMB_S
    else:
        reference, start, t0 = spec, pos0, 0.0
    rec["tilt_deg"] = rec.get("tilt_deg", 0.0)
    return Generated(
        value=reference,
        extra={"start": {"pos_ned_m": start, "yaw_deg": math.degrees(yaw0)},
               "metrics_after_s": t0 + p.settle_s},
        recorded=rec,
    )


# --------------------------------------------------------------------------- paths

PATH_FAMILIES = ("spline_open", "spline_closed", "circle", "ellipse", "helix")


@dataclass(frozen=True, slots=True, kw_only=True)
class PathParams:
    families: tuple[str, ...] = PATH_FAMILIES
    takeoff: float = 0.0  # see the module docstring: paths start in the air
    speed_m_s: tuple[float, float] = (0.3, 2.0)
    stop: float = 0.3  # probability of a stop in the speed profile
    reverse: float = 0.3  # probability of a reversal
    duration_s: float = 30.0  # the profile's horizon (the flight's duration)
    altitude_m: tuple[float, float] = (2.0, 6.0)
    extent_m: float = 16.0
    n_points: tuple[int, int] = (4, 10)
    min_radius_m: float = 1.0
    climb_per_turn_m: tuple[float, float] = (-2.0, 2.0)
    offset_m: tuple[float, float] = (0.0, 2.0)
    yaw: tuple[str, ...] = ("tangent", "fixed", "sine")
    settle_s: float = 5.0

    def __post_init__(self) -> None:
        bad = [f for f in self.families if f not in PATH_FAMILIES]
        if bad or not self.families:
            raise ValueError(f"families must be among {', '.join(PATH_FAMILIES)}, got {list(self.families)}")
        for name in ("takeoff", "stop", "reverse"):
            if not 0.0 <= getattr(self, name) <= 1.0:
                raise ValueError(f"{name} is a probability in [0, 1]")
        _pair_ok(self.speed_m_s, "speed_m_s", 0.05)
        _pair_ok(self.altitude_m, "altitude_m", 0.5)
        _pair_ok(self.offset_m, "offset_m", 0.0)
        _pair_ok(self.climb_per_turn_m, "climb_per_turn_m")
        if not 4 <= self.n_points[0] <= self.n_points[1]:
            raise ValueError("n_points must be [lo, hi] with 4 ≤ lo ≤ hi")
        if not self.min_radius_m > 0.0 or not self.duration_s > 0.0:
            raise ValueError("min_radius_m and duration_s must be > 0")
        if any(y not in ("tangent", "fixed", "sine") for y in self.yaw) or not self.yaw:
            raise ValueError("yaw must be among tangent, fixed, sine")


def _min_radius_m(curve: Any) -> float:
    """Smallest radius of curvature |σ′|³ / |σ′ × σ″| over the curve, sampled finely."""
    lo, hi = (0.0, curve.period) if curve.closed else curve.param_range
    r = math.inf
    for lam in np.linspace(lo, hi, 400):
        _, d1, d2 = curve.derivs(float(lam), 2)
        cx = (d1[1] * d2[2] - d1[2] * d2[1], d1[2] * d2[0] - d1[0] * d2[2], d1[0] * d2[1] - d1[1] * d2[0])
        num = math.hypot(*d1) ** 3
        den = math.hypot(*cx)
        if den > 0.0:
            r = min(r, num / den)
    return r


def _lowest_height_m(curve: Any) -> float:
    """Height above the ground (z = 0) of the curve's lowest point, sampled finely: a spline
    through points at their altitude can swing below them between the points."""
    lo, hi = (0.0, curve.period) if curve.closed else curve.param_range
    return -max(curve.derivs(float(lam), 0)[0][2] for lam in np.linspace(lo, hi, 400))


def _star_points(rng: np.random.Generator, n: int, half: float, alt: float) -> list[list[float]]:
    """n points sorted by angle about the origin (a star-shaped polygon: no self-crossing)."""
    ang = np.sort(rng.uniform(0.0, 2.0 * math.pi, n))
    rad = rng.uniform(0.3 * half, half, n)
    dz = rng.uniform(-0.5, 0.5, n)
    return [[float(r * math.cos(a)), float(r * math.sin(a)), -alt + float(z)] for a, r, z in zip(ang, rad, dz)]


def _path_curve(p: PathParams, family: str, rng: np.random.Generator, v_max: float,
                rec: dict) -> tuple[dict, Any]:
    from mission.paths import path_from_spec

    alt = _u(rng, p.altitude_m)
    half = 0.5 * p.extent_m
    r_min = max(p.min_radius_m, v_max * v_max / (G_M_S2 * math.tan(math.radians(30.0))))
    if family == "circle":
        r = float(rng.uniform(max(r_min, 1.0), 10.0))
        rec["size_m"] = r
        spec = {"kind": "circle", "center_ned_m": [0.0, 0.0, -alt], "radius_m": r,
                "clockwise": bool(rng.uniform() < 0.5), "start_angle_rad": float(rng.uniform(0, 2 * math.pi))}
        return spec, path_from_spec(spec)
    if family == "helix":
        r = float(rng.uniform(max(r_min, 1.5), 8.0))
        climb = _u(rng, p.climb_per_turn_m)
        laps = v_max * p.duration_s / (2.0 * math.pi * r)
        alt = max(alt, 1.5 + max(-climb, 0.0) * laps)  # a negative climb per turn descends
        rec.update(size_m=r, climb_per_turn_m=climb)
        spec = {"kind": "helix", "center_ned_m": [0.0, 0.0, -alt], "radius_m": r,
                "climb_per_turn_m": climb, "clockwise": bool(rng.uniform() < 0.5),
                "start_angle_rad": float(rng.uniform(0, 2 * math.pi))}
        return spec, path_from_spec(spec)
    if family == "ellipse":
        a = float(rng.uniform(3.0, 10.0))
        b = float(rng.uniform(max(math.sqrt(r_min * a), 1.0), a))  # b²/a: its tightest radius
        th = rng.uniform(0.0, math.pi)
        pts = [[a * math.cos(t) * math.cos(th) - b * math.sin(t) * math.sin(th),
                a * math.cos(t) * math.sin(th) + b * math.sin(t) * math.cos(th), -alt]
               for t in np.linspace(0.0, 2.0 * math.pi, 16, endpoint=False)]
        spec = {"kind": "spline", "closed": True, "waypoints_ned_m": pts}
        curve = path_from_spec(spec)
        rec.update(size_m=a, min_radius_m=_min_radius_m(curve))
        return spec, curve
    for _ in range(50):  # random points until the spline through them is not too tight
        n = int(rng.integers(p.n_points[0], p.n_points[1], endpoint=True))
        pts = np.asarray(_star_points(rng, n, half, alt))
        spec = {"kind": "spline", "closed": family == "spline_closed", "waypoints_ned_m": pts.tolist()}
        try:  # a loop in the spline can turn its tangent vertical: draw again
            curve = path_from_spec(spec)
            radius = _min_radius_m(curve)
            if r_min / 2.5 <= radius < r_min:  # a little too tight: spread the points out
                c = pts.mean(axis=0)
                pts[:, :2] = (pts[:, :2] - c[:2]) * (r_min / radius) * 1.05 + c[:2]
                spec["waypoints_ned_m"] = pts.tolist()
                curve = path_from_spec(spec)
                radius = _min_radius_m(curve)
        except SchemaError:
            continue
        if radius >= r_min and _lowest_height_m(curve) >= MIN_PATH_HEIGHT_M:
            break
    else:
        raise ValueError(f"no spline through random points with a curvature radius ≥ {r_min} m "
                         f"and {MIN_PATH_HEIGHT_M} m above the ground in 50 draws")
    rec.update(n_points=n, min_radius_m=radius,
               size_m=float(np.max(np.linalg.norm(pts[:, :2] - pts[:, :2].mean(axis=0), axis=1))))
    return spec, curve


def _speed_profile(p: PathParams, rng: np.random.Generator, length_m: float, closed: bool) -> tuple[list, list]:
    """Piecewise-constant speeds with stops and reversals; an open path is stopped before
    either end (its along-path position stays in [0.5 m, L − 0.5 m])."""
    v = _u(rng, p.speed_m_s)
    values, breaks = [v], []
    t = float(rng.uniform(0.3, 0.6)) * p.duration_s
    if rng.uniform() < p.stop:
        breaks.append(t)
        values.append(0.0)
        t += float(rng.uniform(2.0, 5.0))
    if rng.uniform() < p.reverse:
        breaks.append(t)
        values.append(-_u(rng, p.speed_m_s))
    if closed:
        return values, breaks
    lo, hi = 0.5, length_m - 0.5
    s, out_v, out_b = 0.0, [], []
    edges = [0.0, *breaks, p.duration_s]
    for k, val in enumerate(values):
        t0, t1 = edges[k], edges[k + 1]
        end = s + val * (t1 - t0)
        if val != 0.0 and not lo <= end <= hi:  # it would reach an end: stop there
            t_stop = t0 + ((hi if val > 0 else lo) - s) / val
            if t_stop > t0 + 1e-3:
                out_v.append(val)
                out_b.append(t_stop)
            out_v.append(0.0)
            return out_v, out_b
        out_v.append(val)
        if k < len(breaks):
            out_b.append(breaks[k])
        s = end
    return out_v, out_b


def _path(p: PathParams, rng: np.random.Generator) -> Generated:
    family = str(p.families[int(rng.integers(len(p.families)))])
    rec: dict[str, Any] = {"family": family}
    curve_spec, curve = _path_curve(p, family, rng, p.speed_m_s[1], rec)
    closed = bool(curve.closed)
    length = curve.length_m if math.isfinite(curve.length_m) else 1e9
    speeds, breaks = _speed_profile(p, rng, length, closed or family == "helix")
    rec.update(speed_m_s=max(abs(x) for x in speeds), stops=int(sum(1 for x in speeds if x == 0.0)),
               reversals=int(sum(1 for x in speeds if x < 0.0)),
               length_m=length if length < 1e9 else None)
    yaw_mode = str(p.yaw[int(rng.integers(len(p.yaw)))])
    yaw: dict[str, Any] = {"mode": yaw_mode, "yaw_rad": float(rng.uniform(-math.pi, math.pi))}
    if yaw_mode == "tangent":
        yaw["yaw_rad"] = 0.0
    if yaw_mode == "sine":
        amp = float(rng.uniform(0.2, 1.0))
        yaw.update(amplitude_rad=amp, wavenumber_rad_m=float(rng.uniform(0.2, 1.0)) * _YAW_RATE_MAX_RAD_S / (amp * p.speed_m_s[1]),
                   phase_rad=float(rng.uniform(0, 2 * math.pi)))
    rec["yaw"] = yaw_mode
    lam0 = 0.0 if closed else max(curve.param_range[0], 0.0)
    p0, d1 = curve.derivs(lam0, 1)
    heading = math.atan2(d1[1], d1[0])
    off = _u(rng, p.offset_m)
    ang = float(rng.uniform(0.0, 2.0 * math.pi))
    takeoff = bool(rng.uniform() < p.takeoff)
    start = [p0[0] + off * math.cos(ang), p0[1] + off * math.sin(ang), 0.0 if takeoff else p0[2]]
    rec.update(takeoff=takeoff, offset_m=off)
    yaw0 = heading if yaw_mode != "fixed" else yaw["yaw_rad"]
    return Generated(
        value={"kind": "path", "path": curve_spec,
               "motion": {"mode": "speed", "speed_m_s": speeds, "breaks_s": breaks}, "yaw": yaw},
        extra={"start": {"pos_ned_m": start, "yaw_deg": math.degrees(yaw0)},
               "metrics_after_s": p.settle_s + (3.0 if takeoff else 0.0)},
        recorded=rec,
    )


# --------------------------------------------------------------------------- registry

GENERATORS: dict[str, tuple[type, Callable[[Any, np.random.Generator], Generated]]] = {
    "vector": (VectorParams, _vector),
    "dropout": (DropoutParams, _dropout),
    "trajectory": (TrajectoryParams, _trajectory),
    "path": (PathParams, _path),
}


def _params(name: Any, params: Mapping[str, Any], where: str) -> tuple[Any, Callable]:
    from quadsitl.campaign.spec import CampaignError

    if name not in GENERATORS:
        raise CampaignError(f"{where}.generate", f"unknown generator {name!r} (known: {', '.join(GENERATORS)})")
    cls, fn = GENERATORS[name]
    try:
        return from_mapping(cls, dict(params), where), fn
    except SchemaError as exc:
        raise CampaignError(exc.key_path, exc.reason) from None


def check_generator(name: Any, params: Mapping[str, Any], where: str) -> None:
    """Refuse an unknown generator or bad parameters (a ``CampaignError`` naming the key)."""
    _params(name, params, where)


def generate(name: str, params: Mapping[str, Any], rng: np.random.Generator, where: str) -> Generated:
    cfg, fn = _params(name, params, where)
    return fn(cfg, rng)
