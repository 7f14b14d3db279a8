"""Tracking metrics of a flight, computed on the *true* state (never the estimate); the one
metrics module (``quadsitl fly``, campaigns and the bench read their figures from here).

Pure: an accumulator is fed samples (time, true state, the reference the vehicle was asked
to fly) and summarises them. Samples before ``after_s`` are ignored, so a take-off transient
can be left out.

- ``PositionErrorAccumulator``: RMS, max and final position error against a trajectory.
- ``PathMetrics``: path following, whatever flies the path (TFL, the PID's path follower):
  - transverse error: distance from the true position to its projection on the path (the
    offset is orthogonal to the tangent there, so this is √(ξ₁₁² + ξ₂₁²));
  - along-path speed: ṡ = |σ′|·λ̇ with λ̇ = σ′·v / G_λ (the exact rate of the projection's
    arc length), against v_ref(t) in SPEED mode;
  - yaw error: wrap(ψ − f(s)) with ψ the true ZYX yaw and f the PathReference's yaw command.
  ``add(t_s, truth, ref)`` takes anything with ``pos_ned_m``, ``vel_ned_m_s``, ``q_ned_frd``
  (a ``firmware_sim.bus.TrueState``).
- ``crash_reason``: why a flight counts as crashed (``CrashLimits``), or None.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from firmware_sim.rotations import Vec3, quat_to_euler, tilt_rad, wrap_pi
from mission.paths.path_reference import MotionMode, PathReference, YawMode
from mission.paths.projection import project
from quadsitl.control import path_kernels


@dataclass(frozen=True, slots=True, kw_only=True)
class TrackingSummary:
    rms_pos_err_m: float
    max_pos_err_m: float
    final_pos_err_m: float
    samples: int


class PositionErrorAccumulator:
    """RMS, max and final Euclidean position error against a trajectory reference."""

    def __init__(self, after_s: float) -> None:
        self.after_s = after_s
        self._sum_sq = 0.0
        self._max = 0.0
        self._last = math.nan
        self._n = 0

    def add(self, t_s: float, pos_ned_m: Vec3, ref_pos_ned_m: Vec3) -> None:
        if t_s < self.after_s:
            return
        dx = pos_ned_m[0] - ref_pos_ned_m[0]
        dy = pos_ned_m[1] - ref_pos_ned_m[1]
        dz = pos_ned_m[2] - ref_pos_ned_m[2]
        e2 = dx * dx + dy * dy + dz * dz
        self._sum_sq += e2
        e = math.sqrt(e2)
        if e > self._max:
            self._max = e
        self._last = e
        self._n += 1

    def summary(self) -> TrackingSummary:
        if self._n == 0:
            return TrackingSummary(
                rms_pos_err_m=math.nan, max_pos_err_m=math.nan, final_pos_err_m=math.nan, samples=0
            )
        return TrackingSummary(
            rms_pos_err_m=math.sqrt(self._sum_sq / self._n),
            max_pos_err_m=self._max,
            final_pos_err_m=self._last,
            samples=self._n,
        )


@dataclass(frozen=True, slots=True, kw_only=True)
class CrashLimits:
    max_impact_speed_m_s: float = 3.0  # ground impact faster than this is a crash
    max_tilt_rad: float = math.pi / 2  # tilt beyond this is a crash (inverted)
    # leaving the cube of this side centred on the NED origin is a crash (a fly-away);
    # the envelope's references stay within 20 m of it
    box_side_m: float = 100.0


def crash_reason(
    limits: CrashLimits,
    q_ned_frd: tuple[float, float, float, float],
    impact_speed_m_s: float,
    pos_ned_m: tuple[float, float, float] = (0.0, 0.0, 0.0),
) -> str | None:
    """Why this state counts as a crash, or None."""
    if impact_speed_m_s > limits.max_impact_speed_m_s:
        return f"ground impact at {impact_speed_m_s:.2f} m/s"
    half_m = 0.5 * limits.box_side_m
    if abs(pos_ned_m[0]) > half_m or abs(pos_ned_m[1]) > half_m or abs(pos_ned_m[2]) > half_m:
        x, y, z = pos_ned_m
        return f"left the {limits.box_side_m:.0f} m box at NED ({x:.1f}, {y:.1f}, {z:.1f}) m"
    tilt = tilt_rad(q_ned_frd)
    if tilt > limits.max_tilt_rad:
        return f"tilt {math.degrees(tilt):.0f}° beyond {math.degrees(limits.max_tilt_rad):.0f}°"
    return None


class PathMetrics:
    def __init__(self, after_s: float = 0.0) -> None:
        self.after_s = after_s
        self._lam: float | None = None
        self._n = 0
        self._sum_t2 = 0.0
        self._max_t = 0.0
        self._last_t = math.nan
        self._n_speed = 0
        self._sum_v2 = 0.0
        self._sum_y2 = 0.0

    def add(self, t_s: float, truth, ref: PathReference) -> None:
        path = ref.path
        p, v = truth.pos_ned_m, truth.vel_ned_m_s
        proj = project(path, p, self._lam)
        self._lam = proj.lam
        if t_s < self.after_s:
            return
        d1 = path_kernels.derivs(path, proj.lam)[1]  # the compiled kernels where installed
        rho = math.sqrt(d1[0] ** 2 + d1[1] ** 2 + d1[2] ** 2)
        speed = rho * (d1[0] * v[0] + d1[1] * v[1] + d1[2] * v[2]) / proj.g_lam if proj.in_tube else 0.0
        s = proj.lam if path.unit_speed else path.arc_length(proj.lam)
        yaw = quat_to_euler(truth.q_ned_frd)[2]
        if ref.yaw.mode is YawMode.TANGENT:
            f = math.atan2(d1[1], d1[0]) + ref.yaw.yaw_rad
        else:
            f = ref.yaw.profile(s)[0]
        ey = wrap_pi(yaw - f)
        self._n += 1
        self._sum_t2 += proj.dist_m * proj.dist_m
        self._max_t = max(self._max_t, proj.dist_m)
        self._last_t = proj.dist_m
        self._sum_y2 += ey * ey
        mode, value = ref.motion_at(t_s)
        if mode is MotionMode.SPEED and proj.in_tube:
            # (at a centre of curvature the projection has no along-path speed: G_λ = 0)
            self._n_speed += 1
            self._sum_v2 += (speed - value) ** 2

    def summary(self) -> dict[str, float | None]:
        n = self._n
        return {
            "rms_transverse_err_m": math.sqrt(self._sum_t2 / n) if n else None,
            "max_transverse_err_m": self._max_t if n else None,
            "final_transverse_err_m": self._last_t if n else None,
            "rms_speed_err_m_s": math.sqrt(self._sum_v2 / self._n_speed) if self._n_speed else None,
            "rms_yaw_err_rad": math.sqrt(self._sum_y2 / n) if n else None,
        }
