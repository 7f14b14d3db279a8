"""Smooth time-parameterised trajectories (flat outputs x, y, z, ψ in NED) for GPI and PID.

- ``point_to_point``: a rest-to-rest move, position and yaw along the same degree-9
  smoothstep s(τ) (``mission.primitives``), whose first four derivatives vanish at both ends
  (C⁴ at rest), with the duration set by speed, acceleration and yaw rate limits.
- ``through_waypoints``: a clamped degree-9 interpolating spline through waypoints at given
  (or speed-allocated) times: C⁸ at the interior knots (so C⁴ and better across joins),
  first to fourth derivatives zero at both ends (rest-to-rest). It is the minimiser of
  ∫‖x⁽⁵⁾‖² among such interpolants (the "minimum-crackle" spline; minimum-snap's degree-7
  cousin is only C⁶). A hold (or stop) is a boundary between two such legs.
- Yaw is either given at waypoints or faces the direction of travel; it is a spline of the
  same kind through the knot headings, so ψ̇ and ψ̈ are smooth too.
- ``Sequence`` concatenates finite pieces; ``Hold`` keeps a point; ``TimeScaled`` slows a
  trajectory by a factor α (velocity /α, acceleration /α², ...), which is how feasibility
  repairs an over-fast reference.

``sample(t_s)`` is plain Python floats (Horner on precomputed coefficient tuples): about
20–40 µs per call. Set-up uses numpy/scipy.
"""

from __future__ import annotations

import bisect
import math
from collections.abc import Sequence as Seq
from dataclasses import dataclass

import numpy as np

from mission.flat_reference import FlatReference, Trajectory, Vec3, flat_reference
from mission.primitives import SMOOTHSTEP9, SMOOTHSTEP9_PEAK_ACC, SMOOTHSTEP9_PEAK_RATE, wrap_pi

DEGREE = 9
_FACT = tuple(math.factorial(k) for k in range(DEGREE + 1))
_S9_POLY = np.polynomial.Polynomial(SMOOTHSTEP9)
# s(τ) about τ = ½: the Taylor form PolyChannel keeps
_S9_AT_HALF = tuple(float(_S9_POLY.deriv(k)(0.5)) if k else 0.5 for k in range(DEGREE + 1))


class TrajectoryError(ValueError):
    """A trajectory cannot be built from the given points/times/limits."""


class PolyChannel:
    """A scalar piecewise polynomial (degree ≤ 9) on knots; value and 4 derivatives.

    Pickled as arrays (a plan made in a worker process crosses to the daemon this way): the
    per-segment tuples ``eval`` runs on are rebuilt from them one segment at a time, when a
    segment is first evaluated, so unpickling a 500-segment channel is a copy of a few
    arrays rather than tens of thousands of float objects made while the GIL is held.
    """

    __slots__ = ("knots", "_mids", "_coefs", "_rows", "packed")

    def __init__(self, knots: Seq[float], mids: Seq[float], taylor: Seq[Seq[float]]) -> None:
        # taylor[i][k] = f⁽ᵏ⁾(mid_i)/k!  (exact for polynomials of degree ≤ 9)
        self.knots = tuple(float(k) for k in knots)
        self._mids = tuple(float(m) for m in mids)
        coefs = []
        for c in taylor:
            c = [float(v) for v in c] + [0.0] * (DEGREE + 1 - len(c))
            per_deriv = []
            for m in range(5):  # m-th derivative, descending powers for Horner
                d = [c[k] * _FACT[k] / _FACT[k - m] for k in range(m, DEGREE + 1)]
                per_deriv.append(tuple(reversed(d)))
            coefs.append(tuple(per_deriv))
        self._coefs: list[tuple[tuple[float, ...], ...] | None] = list(coefs)
        self._rows = None
        self.packed = _pack(*self.__getstate__())

    def __getstate__(self) -> tuple:
        rows = np.array([[v for d in self._seg(i) for v in d] for i in range(len(self._coefs))], dtype=float)
        return np.asarray(self.knots, dtype=float), np.asarray(self._mids, dtype=float), rows

    def __setstate__(self, state: tuple) -> None:
        knots, mids, rows = state
        self.knots = tuple(knots.tolist())
        self._mids = tuple(mids.tolist())
        self._rows = rows
        self._coefs = [None] * len(rows)
        self.packed = _pack(knots, mids, rows)

    def _seg(self, i: int) -> tuple[tuple[float, ...], ...]:
        c = self._coefs[i]
        if c is None:  # unpickled: this segment's tuples from its row (10, 9, 8, 7, 6 values)
            rows = self._rows
            assert rows is not None  # set by __setstate__ whenever a segment is None
            row = rows[i].tolist()
            c = (tuple(row[0:10]), tuple(row[10:19]), tuple(row[19:27]), tuple(row[27:34]), tuple(row[34:40]))
            self._coefs[i] = c
        return c

    def segment(self, t: float) -> int:
        i = bisect.bisect_right(self.knots, t) - 1
        return min(max(i, 0), len(self._coefs) - 1)

    def eval(self, t: float) -> tuple[float, float, float, float, float]:
        i = self.segment(t)
        u = t - self._mids[i]
        out = []
        for d in self._seg(i):
            acc = 0.0
            for c in d:
                acc = acc * u + c
            out.append(acc)
        return out[0], out[1], out[2], out[3], out[4]

    @classmethod
    def constant(cls, t0: float, t1: float, value: float) -> PolyChannel:
        return cls((t0, t1), (0.5 * (t0 + t1),), ((value,),))

    def eval_many(self, ts: np.ndarray, order: int) -> np.ndarray:
        """The ``order``-th derivative at many times at once (numpy; set-up and checks only).

        ``ts`` in increasing order (else one call per time): each segment's run of times is
        evaluated by the same Horner scheme as ``eval``, so the values are ``eval``'s.
        """
        ts = np.asarray(ts, dtype=float)
        idx = np.clip(np.searchsorted(self.knots, ts, side="right") - 1, 0, len(self._coefs) - 1)
        out = np.empty_like(ts)
        if len(ts) and np.any(np.diff(idx) < 0):
            for k, t in enumerate(ts):
                out[k] = self.eval(float(t))[order]
            return out
        cuts = np.flatnonzero(np.diff(idx)) + 1
        for lo, hi in zip(np.concatenate(([0], cuts)), np.concatenate((cuts, [len(ts)]))):
            i = int(idx[lo])
            u = ts[lo:hi] - self._mids[i]
            acc = np.zeros_like(u)
            for c in self._seg(i)[order]:
                acc = acc * u + c
            out[lo:hi] = acc
        return out

    @classmethod
    def smoothstep(cls, t0: float, t1: float, a: float, b: float) -> PolyChannel:
        """a → b rest-to-rest along s(τ), τ = (t − t0)/(t1 − t0), on [t0, t1]."""
        duration = t1 - t0
        coefs = [(b - a) * _S9_AT_HALF[k] / duration**k / _FACT[k] for k in range(DEGREE + 1)]
        coefs[0] += a
        return cls((t0, t1), (0.5 * (t0 + t1),), (coefs,))

    @classmethod
    def interpolating(cls, times: Seq[float], values: Seq[float]) -> PolyChannel:
        """Clamped degree-9 spline through (times, values), derivatives 1..4 zero at the ends."""
        t = np.asarray(times, dtype=float)
        if len(t) == 2:  # the spline through two points is exactly the smoothstep
            return cls.smoothstep(float(t[0]), float(t[1]), float(values[0]), float(values[1]))
        zero = [(k, 0.0) for k in range(1, 5)]
        from scipy.interpolate import make_interp_spline  # lazy: ~1 s to import, set-up only

        spl = make_interp_spline(t, np.asarray(values, dtype=float), k=DEGREE, bc_type=(zero, zero))
        mids = 0.5 * (t[:-1] + t[1:])
        # one B-spline evaluation per derivative order over all mid-points (per point, it is
        # the same de Boor evaluation as a scalar call)
        derivs = [spl(mids, nu=k) for k in range(DEGREE + 1)]
        taylor = [[float(derivs[k][i]) / _FACT[k] for k in range(DEGREE + 1)] for i in range(len(mids))]
        return cls(tuple(t), tuple(mids), taylor)


def _pack(knots: np.ndarray, mids: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """A channel as one float array for the compiled sample: n segments, the n + 1 knots,
    the n mid-points, then each segment's row (``__getstate__``: the 10, 9, 8, 7, 6 Horner
    coefficients of the value and its four derivatives)."""
    n = len(mids)
    return np.concatenate(([float(n)], knots, mids, np.asarray(rows, dtype=float).reshape(n * _ROW)))


_ROW = 40  # coefficients per segment in a packed row: 10 + 9 + 8 + 7 + 6


def channel_eval(t: float, packed: np.ndarray) -> tuple[float, float, float, float, float]:
    """``PolyChannel.eval`` on the channel's ``packed`` array: the same segment search
    (``bisect_right``'s comparisons) and the same Horner sums, as a kernel the compiled
    sample inlines (``quadsitl.control.trajectory_kernels``)."""
    n = int(packed[0])
    lo, hi = 0, n + 1
    while lo < hi:  # bisect_right over the knots packed[1 : n + 2]
        mid = (lo + hi) // 2
        if t < packed[1 + mid]:
            hi = mid
        else:
            lo = mid + 1
    i = min(max(lo - 1, 0), n - 1)
    u = t - packed[n + 2 + i]
    row = 2 * n + 2 + _ROW * i
    d0 = d1 = d2 = d3 = d4 = 0.0
    for k in range(10):
        d0 = d0 * u + packed[row + k]
    for k in range(10, 19):
        d1 = d1 * u + packed[row + k]
    for k in range(19, 27):
        d2 = d2 * u + packed[row + k]
    for k in range(27, 34):
        d3 = d3 * u + packed[row + k]
    for k in range(34, 40):
        d4 = d4 * u + packed[row + k]
    return d0, d1, d2, d3, d4


def spline_sample(t: float, x: np.ndarray, y: np.ndarray, z: np.ndarray,
                  yaw: np.ndarray) -> tuple[float, ...]:
    """The four channels at ``t`` (already clamped), 5 values each in the order x, y, z, ψ:
    what ``SplineTrajectory.sample`` reads, as a kernel."""
    a0, a1, a2, a3, a4 = channel_eval(t, x)
    b0, b1, b2, b3, b4 = channel_eval(t, y)
    c0, c1, c2, c3, c4 = channel_eval(t, z)
    w0, w1, w2, _, _ = channel_eval(t, yaw)
    return (a0, a1, a2, a3, a4, b0, b1, b2, b3, b4, c0, c1, c2, c3, c4, w0, w1, w2)


class SplineKernels:
    """The compiled ``spline_sample`` once ``quadsitl.control.trajectory_kernels.install``
    has put it here (``mission`` compiles nothing itself); None: the Python channels."""

    sample = None

    @classmethod
    def use(cls, sample) -> None:
        cls.sample = None if sample is None else staticmethod(sample)


@dataclass(frozen=True, slots=True)
class SplineTrajectory:
    """x, y, z, ψ channels on [0, duration]; sample clamps t to that interval."""

    x: PolyChannel
    y: PolyChannel
    z: PolyChannel
    yaw: PolyChannel

    @property
    def duration_s(self) -> float:
        return self.x.knots[-1]

    @property
    def knots_s(self) -> tuple[float, ...]:
        return self.x.knots

    def derivatives_many(self, ts: np.ndarray) -> tuple[tuple[np.ndarray, ...], tuple[np.ndarray, ...],
                                                        tuple[np.ndarray, ...], np.ndarray]:
        """(velocity, acceleration, jerk) per NED axis and the yaw rate at many times (numpy;
        checks only): the values ``sample`` gives, clamped to [0, duration] alike."""
        t = np.minimum(np.maximum(ts, 0.0), self.x.knots[-1])
        xyz = (self.x, self.y, self.z)
        return (tuple(c.eval_many(t, 1) for c in xyz), tuple(c.eval_many(t, 2) for c in xyz),
                tuple(c.eval_many(t, 3) for c in xyz), self.yaw.eval_many(t, 1))

    def sample(self, t_s: float) -> FlatReference:
        t = min(max(t_s, 0.0), self.x.knots[-1])
        compiled = SplineKernels.sample
        if compiled is not None:  # the same Horner sums, compiled (quadsitl sets it up)
            f = compiled(float(t), self.x.packed, self.y.packed, self.z.packed, self.yaw.packed)
            return flat_reference((f[0], f[5], f[10]), (f[1], f[6], f[11]), (f[2], f[7], f[12]),
                                  (f[3], f[8], f[13]), (f[4], f[9], f[14]), f[15], f[16], f[17])
        x, y, z, w = self.x.eval(t), self.y.eval(t), self.z.eval(t), self.yaw.eval(t)
        return FlatReference(
            pos_ned_m=(x[0], y[0], z[0]),
            vel_ned_m_s=(x[1], y[1], z[1]),
            acc_ned_m_s2=(x[2], y[2], z[2]),
            jerk_ned_m_s3=(x[3], y[3], z[3]),
            snap_ned_m_s4=(x[4], y[4], z[4]),
            yaw_rad=w[0],
            yaw_rate_rad_s=w[1],
            yaw_acc_rad_s2=w[2],
        )


def point_to_point(
    start_ned: Vec3,
    goal_ned: Vec3,
    *,
    max_speed_m_s: float = 2.0,
    max_acc_m_s2: float | None = None,
    max_vertical_speed_m_s: float | None = None,
    yaw_start_rad: float = 0.0,
    yaw_goal_rad: float | None = None,
    max_yaw_rate_rad_s: float = math.radians(60.0),
    min_duration_s: float = 0.0,
) -> SplineTrajectory:
    """A C⁴ rest-to-rest move from ``start_ned`` to ``goal_ned`` (straight line).

    The duration is the least that keeps the peak speed ≤ ``max_speed_m_s`` (and the vertical
    speed, acceleration and yaw rate under theirs). Yaw goes the short way round to
    ``yaw_goal_rad`` (None: keep ``yaw_start_rad``).
    """
    if not max_speed_m_s > 0.0:
        raise TrajectoryError(f"max_speed_m_s must be > 0, got {max_speed_m_s}")
    d = [g - s for s, g in zip(start_ned, goal_ned)]
    dist = math.sqrt(sum(c * c for c in d))
    yaw_goal = yaw_start_rad if yaw_goal_rad is None else yaw_start_rad + wrap_pi(yaw_goal_rad - yaw_start_rad)
    dyaw = abs(yaw_goal - yaw_start_rad)
    duration = max(min_duration_s, dist * SMOOTHSTEP9_PEAK_RATE / max_speed_m_s, dyaw * SMOOTHSTEP9_PEAK_RATE / max_yaw_rate_rad_s)
    if max_vertical_speed_m_s:
        duration = max(duration, abs(d[2]) * SMOOTHSTEP9_PEAK_RATE / max_vertical_speed_m_s)
    if max_acc_m_s2:
        duration = max(duration, math.sqrt(dist * SMOOTHSTEP9_PEAK_ACC / max_acc_m_s2))
    if duration <= 0.0:
        duration = 1e-3  # a zero move: a point, still a valid trajectory
    return SplineTrajectory(
        x=PolyChannel.smoothstep(0.0, duration, start_ned[0], goal_ned[0]),
        y=PolyChannel.smoothstep(0.0, duration, start_ned[1], goal_ned[1]),
        z=PolyChannel.smoothstep(0.0, duration, start_ned[2], goal_ned[2]),
        yaw=PolyChannel.smoothstep(0.0, duration, yaw_start_rad, yaw_goal),
    )


def allocate_times(points: Seq[tuple[float, ...]], speeds_m_s: Seq[float]) -> list[float]:
    """Knot times: chord / speed per segment, before the common rescaling."""
    times = [0.0]
    for a, b, v in zip(points[:-1], points[1:], speeds_m_s):
        chord = math.dist(a, b)
        if chord < 1e-6:
            raise TrajectoryError(f"two consecutive waypoints coincide at {tuple(round(c, 3) for c in a)}")
        times.append(times[-1] + chord / v)
    return times


def through_waypoints(
    points_ned: Seq[Vec3],
    *,
    cruise_speed_m_s: float | Seq[float] = 2.0,
    times_s: Seq[float] | None = None,
    max_acc_m_s2: float | None = None,
    yaws_rad: Seq[float | None] | None = None,
    yaw_start_rad: float | None = None,
) -> SplineTrajectory:
    """Rest-to-rest C⁸ trajectory through ``points_ned`` (≥ 2 points).

    With ``times_s`` the waypoints are passed exactly at those times. Otherwise times are
    chord-proportional (chord / speed of that segment; ``cruise_speed_m_s`` may give one speed
    per segment) and then scaled together so that no segment's peak speed exceeds its speed
    (the tightest one meets it), and the peak acceleration stays ≤ ``max_acc_m_s2``. ``yaws_rad[i]`` is the yaw at point i, None
    meaning "face the direction of travel" there; ``yaw_start_rad`` (if given) overrides the
    first yaw so a leg can start at the heading the vehicle has.
    """
    pts = [tuple(float(c) for c in p) for p in points_ned]
    if len(pts) < 2:
        raise TrajectoryError("need at least two waypoints")
    if times_s is None:
        speeds = ([float(cruise_speed_m_s)] * (len(pts) - 1) if isinstance(cruise_speed_m_s, (int, float))
                  else [float(v) for v in cruise_speed_m_s])
        if len(speeds) != len(pts) - 1:
            raise TrajectoryError(f"{len(speeds)} speeds for {len(pts) - 1} segments")
        if not all(v > 0.0 for v in speeds):
            raise TrajectoryError(f"cruise speeds must be > 0, got {speeds}")
        times = allocate_times(pts, speeds)
        channels = _position_channels(times, pts)
        v_ratio, a_peak = _peaks(channels, times, speeds)
        scale = max(v_ratio, math.sqrt(a_peak / max_acc_m_s2) if max_acc_m_s2 else 0.0)
        times = [t * scale for t in times]
    else:
        times = [float(t) for t in times_s]
        if len(times) != len(pts):
            raise TrajectoryError(f"{len(times)} times for {len(pts)} waypoints")
        if any(b <= a for a, b in zip(times[:-1], times[1:])):
            raise TrajectoryError("waypoint times must increase strictly")
        if times[0] != 0.0:
            raise TrajectoryError("the first waypoint time must be 0")
    x, y, z = _position_channels(times, pts)
    yaw = PolyChannel.interpolating(times, _knot_yaws(pts, times, (x, y), yaws_rad, yaw_start_rad))
    return SplineTrajectory(x=x, y=y, z=z, yaw=yaw)


def _position_channels(times: list[float], pts: list[tuple[float, ...]]) -> tuple[PolyChannel, ...]:
    return tuple(PolyChannel.interpolating(times, [p[i] for p in pts]) for i in range(3))


def _peaks(channels: tuple[PolyChannel, ...], times: list[float], speeds: list[float],
           n: int = 4000) -> tuple[float, float]:
    """(max over segments of peak speed / segment speed, peak acceleration)."""
    ts = np.linspace(0.0, times[-1], n + 1)
    seg = np.clip(np.searchsorted(times, ts, side="right") - 1, 0, len(speeds) - 1)
    v = np.sqrt(sum(c.eval_many(ts, 1) ** 2 for c in channels))
    a2 = sum(c.eval_many(ts, 2) ** 2 for c in channels)
    return float(np.max(v / np.asarray(speeds)[seg])), math.sqrt(float(np.max(a2)))


def _knot_yaws(
    pts: list[tuple[float, ...]],
    times: list[float],
    xy: tuple[PolyChannel, PolyChannel],
    yaws: Seq[float | None] | None,
    yaw_start: float | None,
) -> list[float]:
    n = len(pts)
    given: list[float | None] = list(yaws) if yaws is not None else [None] * n
    if len(given) != n:
        raise TrajectoryError(f"{len(given)} yaws for {n} waypoints")
    if yaw_start is not None:
        given[0] = yaw_start
    heading: list[float | None] = []
    for i in range(n):
        if given[i] is not None:
            heading.append(given[i])
            continue
        if i == 0 or i == n - 1:
            a, b = (pts[0], pts[1]) if i == 0 else (pts[-2], pts[-1])
            dn, de = b[0] - a[0], b[1] - a[1]
        else:
            dn, de = xy[0].eval(times[i])[1], xy[1].eval(times[i])[1]
        heading.append(math.atan2(de, dn) if math.hypot(dn, de) > 1e-3 else None)
    # vertical moves have no heading: keep the previous one (or the next, at the start)
    last = next((h for h in heading if h is not None), 0.0)
    out = []
    for h in heading:
        last = last if h is None else h
        out.append(last)
    # unwrap so the spline turns the short way between knots
    for i in range(1, n):
        out[i] = out[i - 1] + wrap_pi(out[i] - out[i - 1])
    return out


@dataclass(frozen=True, slots=True, kw_only=True)
class Hold:
    """Stay at a point with a heading for ``duration_s`` (may be ``math.inf``)."""

    pos_ned_m: Vec3
    yaw_rad: float = 0.0
    duration_s: float = math.inf

    def sample(self, t_s: float) -> FlatReference:
        return FlatReference(pos_ned_m=self.pos_ned_m, yaw_rad=self.yaw_rad)


@dataclass(frozen=True, slots=True)
class TimeScaled:
    """``base`` slowed down by ``scale`` ≥ 1 (same geometry, every derivative scaled)."""

    base: Trajectory
    scale: float

    @property
    def duration_s(self) -> float:
        return self.base.duration_s * self.scale

    def sample(self, t_s: float) -> FlatReference:
        r = self.base.sample(t_s / self.scale)
        k1 = 1.0 / self.scale
        k2, k3, k4 = k1 * k1, k1 * k1 * k1, k1 * k1 * k1 * k1
        return flat_reference(r.pos_ned_m, _scaled(r.vel_ned_m_s, k1), _scaled(r.acc_ned_m_s2, k2),
                              _scaled(r.jerk_ned_m_s3, k3), _scaled(r.snap_ned_m_s4, k4), r.yaw_rad,
                              r.yaw_rate_rad_s * k1, r.yaw_acc_rad_s2 * k2)


def _scaled(v: Vec3, k: float) -> Vec3:
    return (v[0] * k, v[1] * k, v[2] * k)


def start_times(durations_s) -> tuple[tuple[float, ...], float]:
    """Start time of each of consecutive pieces, and their total duration."""
    starts, t = [], 0.0
    for d in durations_s:
        starts.append(t)
        t += d
    return tuple(starts), t


class Sequence:
    """Finite trajectories one after another; after the last, its final sample is held."""

    __slots__ = ("pieces", "starts_s", "_duration")

    def __init__(self, pieces: Seq[Trajectory]) -> None:
        if not pieces:
            raise TrajectoryError("empty sequence")
        self.pieces = tuple(pieces)
        self.starts_s, self._duration = start_times(p.duration_s for p in self.pieces)

    @property
    def duration_s(self) -> float:
        return self._duration

    def piece_at(self, t_s: float) -> int:
        return max(bisect.bisect_right(self.starts_s, t_s) - 1, 0)

    def sample(self, t_s: float) -> FlatReference:
        i = self.piece_at(t_s)
        piece = self.pieces[i]
        local = t_s - self.starts_s[i]
        if local > piece.duration_s and i == len(self.pieces) - 1:
            local = piece.duration_s
        return piece.sample(local)
