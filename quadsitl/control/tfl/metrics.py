"""Path-following metrics on the *true* state (pure; CORE's ``quadsitl fly`` feeds it).

- transverse error: distance from the true position to its projection on the path (the
  offset is orthogonal to the tangent there, so this is √(ξ₁₁² + ξ₂₁²));
- along-path speed: ṡ = |σ′|·λ̇ with λ̇ = σ′·v / G_λ (the exact rate of the projection's arc
  length), against v_ref(t) in SPEED mode;
- yaw error: wrap(ψ − f(s)) with ψ the true ZYX yaw and f the PathReference's yaw command.

Samples before ``after_s`` (convergence) are ignored. ``add(t_s, truth, ref)`` takes
anything with ``pos_ned_m``, ``vel_ned_m_s``, ``q_ned_frd`` (a ``firmware_sim.bus.TrueState``).
"""

from __future__ import annotations

import math

from firmware_sim.rotations import quat_to_euler, wrap_pi
from mission.paths.projection import project
from mission.paths.path_reference import MotionMode, PathReference, YawMode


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
        d = path.derivs(proj.lam, 1)
        d1 = d[1]
        rho = math.sqrt(d1[0] ** 2 + d1[1] ** 2 + d1[2] ** 2)
        speed = rho * (d1[0] * v[0] + d1[1] * v[1] + d1[2] * v[2]) / proj.g_lam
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
        if mode is MotionMode.SPEED:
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
