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

The per-tick arithmetic is :func:`follow` (and :func:`warm_follow`, the warm-started Newton
projection then ``follow``): plain floats on the curve's kernel data
(``mission.paths.kernel``), compiled at set-up (``quadsitl.kernels``); the readable Python
functions are the reference, and the compiled ones fly the same bits.
"""

from __future__ import annotations

import math

from mission.flat_reference import FlatReference
from mission.paths import MotionMode, YawMode, kernel as pk, project
from quadsitl.control import path_kernels
from quadsitl.kernels import callable_from_kernels, compiled, jit_enabled

# Motion and yaw modes as the kernel's integers.
SPEED, POINT, ACCEL = 0, 1, 2
YAW_FIXED, YAW_SINE, YAW_TANGENT = 0, 1, 2

WARM_ITERS = 12  # the warm-started Newton's iterations (``project``'s default)


def follow(data, closed, lo, hi, lam, dist, t_us, t_prev, has_t_prev, mode, value, v_cmd, has_v_cmd,
           vx, vy, vz, k_point, v_max, brake_acc, fade_start_m, fade_end_m, yaw_mode, yaw_rad, yaw_amp,
           yaw_k, yaw_phase):
    """The reference from the projection (λ, distance) of the vehicle: returns
    ``(λ, v_cmd, has_v_cmd, p, v, a (9 floats), yaw, yaw rate)``; λ is clamped to an open
    curve's range, ``v_cmd`` is the ACCEL speed command (``has_v_cmd`` once started)."""
    # An open curve ends at its parameter range; a closed one has no ends: λ stays
    # unwrapped (lap after lap), so the closing point is crossed like any other.
    if not closed:
        lam = lo if lam < lo else hi if lam > hi else lam
    d = pk.derivs(data, lam)
    p, d1, d2 = d[0], d[1], d[2]
    sp = math.sqrt(d1[0] * d1[0] + d1[1] * d1[1] + d1[2] * d1[2])
    tx, ty, tz = d1[0] / sp, d1[1] / sp, d1[2] / sp
    # d²σ/ds² = (σ″ − (σ″·t) t) / |σ′|²  (the curvature vector)
    a_t = d2[0] * tx + d2[1] * ty + d2[2] * tz
    inv = 1.0 / (sp * sp)
    kx, ky, kz = (d2[0] - a_t * tx) * inv, (d2[1] - a_t * ty) * inv, (d2[2] - a_t * tz) * inv
    s = pk.arc_length(data, lam)

    dt = (t_us - t_prev) * 1e-6 if has_t_prev else 0.0
    acc_along = 0.0
    if mode == SPEED:
        v = value
    elif mode == POINT:
        e = value - s
        v = k_point * e
        vb = math.sqrt(2.0 * brake_acc * abs(e))  # still able to stop at s*
        if abs(v) > vb:
            v = vb if e > 0.0 else -vb
    else:
        if not has_v_cmd:
            v_cmd = vx * tx + vy * ty + vz * tz
            has_v_cmd = True
        v_cmd += value * dt
        v = v_cmd
        acc_along = value
    v = v_max if v > v_max else -v_max if v < -v_max else v
    # approach first: fade the along-path speed with the distance to the path
    if dist > fade_start_m:
        f = 1.0 - (dist - fade_start_m) / (fade_end_m - fade_start_m)
        f = 0.0 if f < 0.0 else f
        v *= f
        acc_along *= f
    if not closed and ((lam <= lo and v < 0.0) or (lam >= hi and v > 0.0)):
        v = acc_along = 0.0  # at the end of an open curve
    v2 = v * v

    if yaw_mode == YAW_TANGENT:
        h2 = tx * tx + ty * ty
        yaw = math.atan2(ty, tx) + yaw_rad
        yaw_rate = (tx * ky - ty * kx) / h2 * v if h2 > 1e-9 else 0.0
    else:
        f0, f1, _ = pk.yaw_profile(yaw_mode, yaw_rad, yaw_amp, yaw_k, yaw_phase, s)
        yaw, yaw_rate = f0, f1 * v
    return (lam, v_cmd, has_v_cmd, p[0], p[1], p[2], tx * v, ty * v, tz * v,
            kx * v2 + tx * acc_along, ky * v2 + ty * acc_along, kz * v2 + tz * acc_along, yaw, yaw_rate)


def warm_follow(data, closed, lo, hi, px, py, pz, guess, t_us, t_prev, has_t_prev, mode, value, v_cmd,
                has_v_cmd, vx, vy, vz, k_point, v_max, brake_acc, fade_start_m, fade_end_m, yaw_mode,
                yaw_rad, yaw_amp, yaw_k, yaw_phase):
    """``project``'s warm start (Newton from ``guess``) then :func:`follow`; ``(False, …)``
    when Newton did not converge (the caller then projects with ``project``'s global search)."""
    lam, dist, _, ok, _ = pk.newton(data, px, py, pz, guess, WARM_ITERS)
    if not ok:
        return False, (lam, v_cmd, has_v_cmd, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    return True, follow(data, closed, lo, hi, lam, dist, t_us, t_prev, has_t_prev, mode, value, v_cmd,
                        has_v_cmd, vx, vy, vz, k_point, v_max, brake_acc, fade_start_m, fade_end_m,
                        yaw_mode, yaw_rad, yaw_amp, yaw_k, yaw_phase)


def kernels() -> tuple:
    """(``follow``, ``warm_follow``) compiled (warmed on a line, every argument's type as in
    flight), or the Python ones with ``QUADSITL_JIT=0``; also installs the projection's."""
    path_kernels.install()
    if not jit_enabled():
        return follow, warm_follow
    callable_from_kernels(pk.yaw_profile, follow)
    data = path_kernels._WARM_CURVE.kernel_arrays
    common = (0, 0, False, SPEED, 0.0, 0.0, False, 0.0, 0.0, 0.0, 1.0, 1.0, 1.0, 0.5, 2.0, YAW_FIXED,
              0.0, 1.0, 1.0, 0.0)
    inf = math.inf
    return (compiled(follow, data, False, -inf, inf, 0.0, 0.0, *common, one_signature=True),
            compiled(warm_follow, data, False, -inf, inf, 0.0, 0.0, -1.0, 0.0, *common, one_signature=True))


def flat_reference(floats: tuple) -> FlatReference:
    """The ``FlatReference`` of :meth:`PathTracker.flat_floats`' 11 floats."""
    px, py, pz, vx, vy, vz, ax, ay, az, yaw, yaw_rate = floats
    return FlatReference(pos_ned_m=(px, py, pz), vel_ned_m_s=(vx, vy, vz), acc_ned_m_s2=(ax, ay, az),
                         yaw_rad=yaw, yaw_rate_rad_s=yaw_rate)


class PathTracker:
    """Per-controller state (the warm-start λ, the ACCEL speed command)."""

    __slots__ = ("_curve", "_data", "_closed", "_lo", "_hi", "_lam", "_v_cmd", "_t_prev", "k_point",
                 "v_max", "brake_acc", "fade_start_m", "fade_end_m", "_follow", "_warm_follow")

    def __init__(self, *, k_point: float, v_max: float, brake_acc_m_s2: float,
                 fade_start_m: float = 0.5, fade_end_m: float = 2.0) -> None:
        self.brake_acc = brake_acc_m_s2
        self._curve: object | None = None  # the curve ``_lam`` is on
        self._data: tuple = ()  # its kernel data, whether closed, its parameter range
        self._closed = False
        self._lo = self._hi = 0.0
        self._lam: float | None = None
        self._v_cmd: float | None = None
        self._t_prev: int | None = None
        self.k_point = k_point
        self.v_max = v_max
        self.fade_start_m = fade_start_m
        self.fade_end_m = fade_end_m
        self._follow, self._warm_follow = kernels()

    def reset(self) -> None:
        self._curve = None
        self._lam = None
        self._v_cmd = None
        self._t_prev = None

    def flat(self, t_us: int, pos_ned_m, vel_ned_m_s, ref) -> FlatReference:
        return flat_reference(self.flat_floats(t_us, pos_ned_m, vel_ned_m_s, ref))

    def flat_floats(self, t_us: int, pos_ned_m, vel_ned_m_s, ref) -> tuple:
        """:meth:`flat` as 11 floats (position, velocity, acceleration, yaw, yaw rate), without
        building the message (the PID's per-tick path)."""
        curve = ref.path
        if curve is not self._curve:
            # a new path (the PID flies a mission's paths without re-engaging): the last one's λ
            # is no warm start here; on a closed curve it picked the branch a lap on, and the
            # end's point command flew the lap back
            self._curve, self._lam, self._v_cmd = curve, None, None
            # the data form this tracker's kernels take (arrays for the compiled ones)
            self._data = curve.kernel_data if self._follow is follow else curve.kernel_arrays
            self._closed = bool(curve.closed)
            lo, hi = curve.param_range
            self._lo, self._hi = float(lo), float(hi)
        mode, value = ref.motion_at(t_us * 1e-6)
        yc = ref.yaw
        # identity tests, not a dict: hashing an Enum member runs Python code
        motion = SPEED if mode is MotionMode.SPEED else POINT if mode is MotionMode.POINT else ACCEL
        ym = yc.mode
        yaw_mode = YAW_TANGENT if ym is YawMode.TANGENT else YAW_SINE if ym is YawMode.SINE else YAW_FIXED
        has_t, has_v = self._t_prev is not None, self._v_cmd is not None
        args = (t_us, self._t_prev if has_t else 0, has_t, motion, float(value),
                self._v_cmd if has_v else 0.0, has_v, float(vel_ned_m_s[0]), float(vel_ned_m_s[1]),
                float(vel_ned_m_s[2]), self.k_point, self.v_max, self.brake_acc, self.fade_start_m,
                self.fade_end_m, yaw_mode, yc.yaw_rad, yc.amplitude_rad, yc.wavenumber_rad_m,
                yc.phase_rad)
        out = None
        if self._lam is not None:
            ok, out = self._warm_follow(self._data, self._closed, self._lo, self._hi, float(pos_ned_m[0]),
                                        float(pos_ned_m[1]), float(pos_ned_m[2]), self._lam, *args)
            if not ok:
                out = None
        if out is None:  # no warm start, or it failed: the projection's global search
            pr = project(curve, pos_ned_m, self._lam)
            out = self._follow(self._data, self._closed, self._lo, self._hi, pr.lam, pr.dist_m, *args)
        self._t_prev = t_us
        lam, v_cmd, has_v = out[0], out[1], out[2]
        self._lam = lam
        self._v_cmd = v_cmd if has_v else None
        return out[3:]
