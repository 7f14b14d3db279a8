"""Paths for the baseline: turn a ``PathReference`` into the ``FlatReference`` the PID tracks.

Frames and units: NED, metres, seconds. The baseline has no path-following law of its own
(that is TFL's contribution); it flies a path the conventional way — project the vehicle
onto the curve (``mission.paths.projection``, warm-started), and track the projected point
with the path's tangent times the commanded along-path speed as velocity feed-forward and
the centripetal term ``v² d²σ/ds²`` as acceleration feed-forward. The position error is then
purely transverse, the along-path motion comes from the feed-forward and the velocity loop.

Along-path motion (``PathReference.motion``): SPEED tracks the profile; POINT commands
``v = K (s* − s)``, limited to what can brake to rest at s* and to ±v_max; ACCEL integrates the commanded acceleration into a speed
command (started from the measured along-path speed). Far from the path the along-path speed
fades out (full within ``fade_start_m``, zero beyond ``fade_end_m``): approach first, then fly.

Yaw: FIXED and SINE from ``YawCommand.profile(s)`` (rate = f′(s) ṡ), TANGENT from the heading
of the tangent (rate from its curvature).
"""

from __future__ import annotations

import math

from mission.flat_reference import FlatReference
from mission.paths import MotionMode, YawMode, project


class PathTracker:
    """Per-controller state (the warm-start λ, the ACCEL speed command)."""

    __slots__ = ("_curve", "_lam", "_v_cmd", "_t_prev", "k_point", "v_max", "brake_acc", "fade_start_m",
                 "fade_end_m")

    def __init__(self, *, k_point: float, v_max: float, brake_acc_m_s2: float,
                 fade_start_m: float = 0.5, fade_end_m: float = 2.0) -> None:
        self.brake_acc = brake_acc_m_s2
        self._curve: object | None = None  # the curve ``_lam`` is on
        self._lam: float | None = None
        self._v_cmd: float | None = None
        self._t_prev: int | None = None
        self.k_point = k_point
        self.v_max = v_max
        self.fade_start_m = fade_start_m
        self.fade_end_m = fade_end_m

    def reset(self) -> None:
        self._curve = None
        self._lam = None
        self._v_cmd = None
        self._t_prev = None

    def flat(self, t_us: int, pos_ned_m, vel_ned_m_s, ref) -> FlatReference:
        curve = ref.path
        if curve is not self._curve:
            # a new path (the PID flies a mission's paths without re-engaging): the last one's λ
            # is no warm start here; on a closed curve it picked the branch a lap on, and the
            # end's point command flew the lap back
            self._curve, self._lam, self._v_cmd = curve, None, None
        pr = project(curve, pos_ned_m, self._lam)
        lam = pr.lam
        # An open curve ends at its parameter range; a closed one has no ends: λ stays
        # unwrapped (lap after lap), so the closing point is crossed like any other.
        closed = curve.closed
        lo, hi = curve.param_range
        if not closed:
            lam = lo if lam < lo else hi if lam > hi else lam
        self._lam = lam
        p, d1, d2 = curve.derivs(lam, 2)
        sp = math.sqrt(d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2])
        tx, ty, tz = d1[0] / sp, d1[1] / sp, d1[2] / sp
        # d²σ/ds² = (σ″ − (σ″·t) t) / |σ′|²  (the curvature vector)
        a_t = d2[0] * tx + d2[1] * ty + d2[2] * tz
        inv = 1.0 / (sp * sp)
        kx, ky, kz = (d2[0] - a_t * tx) * inv, (d2[1] - a_t * ty) * inv, (d2[2] - a_t * tz) * inv
        s = curve.arc_length(lam)

        t_s = t_us * 1e-6
        dt = 0.0 if self._t_prev is None else (t_us - self._t_prev) * 1e-6
        self._t_prev = t_us
        mode, value = ref.motion_at(t_s)
        acc_along = 0.0
        if mode is MotionMode.SPEED:
            v = value
        elif mode is MotionMode.POINT:
            e = value - s
            v = self.k_point * e
            vb = math.sqrt(2.0 * self.brake_acc * abs(e))  # still able to stop at s*
            if abs(v) > vb:
                v = vb if e > 0.0 else -vb
        else:
            if self._v_cmd is None:
                self._v_cmd = vel_ned_m_s[0] * tx + vel_ned_m_s[1] * ty + vel_ned_m_s[2] * tz
            self._v_cmd += value * dt
            v = self._v_cmd
            acc_along = value
        v = self.v_max if v > self.v_max else -self.v_max if v < -self.v_max else v
        # approach first: fade the along-path speed with the distance to the path
        d = pr.dist_m
        if d > self.fade_start_m:
            f = 1.0 - (d - self.fade_start_m) / (self.fade_end_m - self.fade_start_m)
            f = 0.0 if f < 0.0 else f
            v *= f
            acc_along *= f
        if not closed and ((lam <= lo and v < 0.0) or (lam >= hi and v > 0.0)):
            v = acc_along = 0.0  # at the end of an open curve
        v2 = v * v

        yc = ref.yaw
        if yc.mode is YawMode.TANGENT:
            h2 = tx * tx + ty * ty
            yaw = math.atan2(ty, tx) + yc.yaw_rad
            yaw_rate = (tx * ky - ty * kx) / h2 * v if h2 > 1e-9 else 0.0
        else:
            f0, f1, _ = yc.profile(s)
            yaw, yaw_rate = f0, f1 * v
        return FlatReference(
            pos_ned_m=p,
            vel_ned_m_s=(tx * v, ty * v, tz * v),
            acc_ned_m_s2=(kx * v2 + tx * acc_along, ky * v2 + ty * acc_along, kz * v2 + tz * acc_along),
            yaw_rad=yaw,
            yaw_rate_rad_s=yaw_rate,
        )
