"""TFL path-following controller (Akhtar, Waslander, Nielsen, CDC 2012), NED/FRD.

One step: project the position on the path (eq. 9, warm-started), evaluate the outputs,
their Lie derivatives and D (``outputs.evaluate``, eqs. 10–16), choose the auxiliary inputs
(eqs. 18–20 with integral action, gains from poles at load time), apply the feedback (17)
u = D⁻¹(v − L_f⁴), and integrate the dynamic extension (eq. 7: ζ̇₁ = ζ₂, ζ̇₂ = u₁); the
wrench is thrust ζ₁ (plus a rotor-lag lead τ_r ζ₂) and torques (u₂, u₃, u₄).

Added to the paper (each switchable in ``TflConfig``, which says why): the model's linear
drag and a disturbance observer's d̂ in the jets (``outputs.evaluate``), a transverse entry
reference ξ* that (18) tracks, integral action on every chain.

Guards: ζ₁ is kept in [min_thrust_frac·W, max_thrust_frac·ΣT_max] (D ∝ ζ₁²); beyond
``singular_tilt_rad`` (D → singular at ±90°), near a centre of curvature (G_λ → 0) or with a
singular D the controller holds a level attitude at hover thrust and reports DEGRADED; rotor
feasibility is checked every step: when the rotor thrusts u implies leave their limits, the
auxiliary inputs are scaled down (v → αv, the largest feasible α; SATURATED, integrators
frozen). It engages (ζ₁ = the
thrust it is handed, or hover thrust; ζ₂ = 0; integrators 0) only near the path and near
level, else CANNOT_ENGAGE with the reason.

Per tick the flight stack calls ``step_wrench``: the wrench as four floats, the step's
``ControlOutput`` built by ``last_output`` when something reads it (telemetry, logging);
``step`` is the two. The arithmetic is ``tfl.kernels`` (compiled on one array, the arena,
that holds the curve, the constants and the state; ``_C``, ``_G`` and ``_st`` are views of
it), the guards, holds and messages are here.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from firmware_sim.rotations import quat_from_euler, quat_mul, quat_to_dcm
from mission.flat_reference import FlatReference
from mission.paths.path_reference import MotionCommand, MotionMode, PathReference
from mission.paths.projection import G_MARGIN, project, tube_reason
from quadsitl.control.base import ControlOutput, ControlStatus, WrenchCommand
from quadsitl.control.model import VehicleModel
from quadsitl.control.tfl import kernels as tk
from quadsitl.control.tfl.config import ChainGains, TflConfig, chain_gains
from quadsitl.control.tfl.kernels import kernels
from quadsitl.control.tfl.outputs import yaw_code
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.kernels import jit_enabled

_FIRST = {MotionMode.POINT: 0, MotionMode.SPEED: 1, MotionMode.ACCEL: 2}
_POINT, _SPEED = MotionMode.POINT, MotionMode.SPEED
_STATUS = {tk.OK: ControlStatus.OK, tk.SATURATED_ROTORS: ControlStatus.SATURATED,
           tk.SATURATED_THRUST: ControlStatus.SATURATED, tk.DEGRADED: ControlStatus.DEGRADED}
_HOLD_WN, _HOLD_ZETA, _HOLD_KV = 4.0, 0.8, 2.0
_NOT_STEPPED = ControlOutput(wrench=WrenchCommand(thrust_n=0.0, torque_frd_n_m=(0.0, 0.0, 0.0)),
                             status=ControlStatus.CANNOT_ENGAGE, reason="not stepped yet")
_GROUND_Z_M = 0.15


def _chain_limits(g: ChainGains, first: int, by_order: dict[int, float]) -> tuple[float, ...]:
    """``nested_feedback`` clips for a chain whose lowest error is derivative ``first`` (the
    integral, if any, one below): the clip of each error's command by its derivative order."""
    orders = range(first - (1 if g.integral else 0), first + len(g.k) - (1 if g.integral else 0))
    return tuple(by_order.get(o, 0.0) for o in orders)


class TflController:
    name = "tfl"

    def __init__(self, model: VehicleModel, cfg: TflConfig, dt_s: float) -> None:
        self.model, self.cfg, self.dt_s = model, cfg, dt_s
        J = np.asarray(model.inertia_kg_m2, dtype=float)
        self._J = tuple(tuple(float(v) for v in row) for row in J)
        self._Jinv = tuple(tuple(float(v) for v in row) for row in np.linalg.inv(J))
        self._m, self._g = model.mass_kg, model.gravity_m_s2
        self._weight = model.weight_n
        self._tmin = cfg.min_thrust_frac * self._weight
        self._tmax = cfg.max_thrust_frac * model.max_total_thrust_n
        self._tau_r = sum(r.time_constant_s for r in model.rotors) / len(model.rotors)
        cd = model.linear_drag_frd_n_s_m
        self._drag = tuple(c / self._m for c in cd) if cfg.drag_model and any(cd) else None
        # wrench (T, τx, τy, τz) = W · rotor thrusts (FRD: force −T e₃ at r gives τ = (−r_y T, r_x T, 0))
        W = np.array([[1.0] * len(model.rotors),
                      [-r.pos_frd_m[1] for r in model.rotors],
                      [r.pos_frd_m[0] for r in model.rotors],
                      [r.yaw_torque_sign * r.torque_per_thrust_m for r in model.rotors]])
        self._mix = tuple(tuple(float(v) for v in row) for row in np.linalg.pinv(W))
        self._rotor_lim = tuple((r.min_thrust_n, r.max_thrust_n) for r in model.rotors)
        a_max = cfg.integral_accel_limit_m_s2  # the integrators' clamp, as an acceleration
        if cfg.disturbance_observer_rad_s > 0.0 and cfg.observer_integral_accel_limit_m_s2 > 0.0:
            a_max = cfg.observer_integral_accel_limit_m_s2  # d̂ carries the steady part
        self._gx = chain_gains(cfg.transverse_poles, 4, 2, a_max)
        self._gmode = {MotionMode.POINT: chain_gains(cfg.point_poles, 4, 2, a_max),
                       MotionMode.SPEED: chain_gains(cfg.speed_poles, 3, 1, a_max),
                       MotionMode.ACCEL: chain_gains(cfg.accel_poles, 2, 0, a_max)}
        self._gyaw = chain_gains(cfg.yaw_poles, 2, None, cfg.integral_yaw_acc_limit_rad_s2)
        # nested-saturation clips per chain error (``nested_feedback``), by derivative order
        lim = {1: cfg.nested_speed_limit_m_s, 2: cfg.nested_accel_limit_m_s2, 3: cfg.nested_jerk_limit_m_s3}
        self._xlim = _chain_limits(self._gx, 0, lim)
        self._mlim = {mode: _chain_limits(g, _FIRST[mode], lim) for mode, g in self._gmode.items()}
        self._ylim = _chain_limits(self._gyaw, 0, {1: cfg.nested_yaw_rate_limit_rad_s})
        self._fcoef = {n: tuple(math.comb(n, i) * cfg.motion_filter_rad_s ** (n - i) for i in range(n))
                       for n in (2, 3, 4)}
        self._ecoef = tuple(math.comb(4, i) * cfg.entry_filter_rad_s ** (4 - i) for i in range(4))
        self._hold_kp, self._hold_kd = _HOLD_WN ** 2, 2.0 * _HOLD_ZETA * _HOLD_WN
        # the per-tick arithmetic (``tfl.kernels``): compiled here, at set-up, or the Python kernels;
        # its constants and state as flat sequences (arrays for the compiled kernels)
        ks = kernels()
        self._kernel, self._newton = ks.step, ks.newton
        self._arena_kernel: Any = ks.arena_step
        self._arrays = jit_enabled()  # the compiled kernels take the curves' arrays
        C = self._constants(model)
        self._A: np.ndarray | None = None  # the compiled step's arena (``tfl.kernels.arena_step``)
        self._C: Any
        self._G: Any
        self._st: Any  # lists for the Python kernels, views of the arena for the compiled one
        if self._arena_kernel is not None:  # C, G and st are views of it
            self._A = np.zeros(tk.arena_layout(len(C))[2])
            self._A[tk.A_NC] = len(C)
            self._arena_views()
            self._C[:], self._G[:] = C, self._chains()
        else:
            self._C, self._G, self._st = C, self._chains(), [0.0] * tk.STATE_LEN
        self._yaw_cmd: object | None = None  # the yaw command of the last ref, and its kernel form
        self._motion_cmd: MotionCommand | None = None  # and its motion command, and (``_load_motion``)
        self._motion_const: tuple[MotionMode, float] | None = None
        self._yaw: tuple = (0, (0.0, 0.0, 0.0, 0.0))
        self._data: tuple = ()  # the path's data for the kernels (``mission.paths.kernel``)
        self._range = (0.0, 0.0)  # and its param_range
        # the last step's message (``last_output``), or None: built from the kernel's result
        # ``_r`` and ``_pending`` (mode, value, why out of the tube) when read
        self._last: ControlOutput | None = _NOT_STEPPED
        self._r: tuple = ()
        self._pending: tuple = ()
        # ``observer_fix_gap_s``/``observer_fix_hold_s``: the gap and the hold in µs (None: off)
        hold = cfg.observer_fix_hold_s > 0.0 and cfg.observer_fix_gap_s > 0.0
        self._fix_gap_us = round(cfg.observer_fix_gap_s * 1e6) if hold else None
        self._fix_hold_us = round(cfg.observer_fix_hold_s * 1e6)
        self._hold_dead_reckoning = hold and cfg.observer_held_dead_reckoning
        self._reset(model.weight_n)

    def _arena_views(self) -> None:
        A = self._A
        assert A is not None
        g, s, _ = tk.arena_layout(int(A[tk.A_NC]))
        self._C, self._G, self._st = A[tk.A_HEAD:g], A[g:s].reshape(5, tk.G_COLS), A[s:s + tk.STATE_LEN]

    def _load_path(self, path) -> None:
        """A new curve: its data for the kernels (and into the arena, grown if it has no room)."""
        self._data = data = path.kernel_arrays if self._arrays else path.kernel_data
        self._range = path.param_range
        A = self._A
        if A is None:
            return
        n = tk.arena_size(int(A[tk.A_NC]), data)
        if len(A) < n:
            head = tk.arena_layout(int(A[tk.A_NC]))[2]
            self._A = np.zeros(n)
            self._A[:head] = A[:head]
            self._arena_views()
        tk.arena_load_path(self._A, data, path.unit_speed, path.closed, *self._range)

    def _load_yaw(self, yaw: object) -> None:
        self._yaw_cmd, self._yaw = yaw, yaw_code(yaw)
        if self._A is not None:
            self._A[tk.A_YAW] = self._yaw[0]
            self._A[tk.A_YAW + 1:tk.A_YAW + 5] = self._yaw[1]

    def _load_motion(self, m: MotionCommand) -> None:
        """A new motion command: ``motion_at``'s (mode, value) where it does not depend on the
        time (POINT; one speed or acceleration, a profile without breaks), else None."""
        prof = m.speed if m.mode is _SPEED else m.accel
        self._motion_cmd = m
        self._motion_const = ((m.mode, m.target_s_m) if m.mode is _POINT else
                              (m.mode, prof.values[0]) if not prof.breaks_s else None)

    def _run(self, path, lam0: float, g0: float, dist0: float, out0: bool, warm: bool, est: StateEstimate,
             first: int, value: float, new_mode: bool, dt: float) -> tuple:
        """``tfl.kernels.tfl_step``: compiled on the arena, or the Python kernel."""
        if self._A is not None:
            return self._arena_kernel(self._A, lam0, g0, dist0, out0, warm, est.pos_ned_m, est.vel_ned_m_s,
                                      est.q_ned_frd, est.rate_frd_rad_s, first, value, new_mode, dt)
        lo, hi = self._range
        return self._kernel(self._data, path.unit_speed, path.closed, lo, hi, lam0, g0, dist0, out0, warm,
                            est.pos_ned_m, est.vel_ned_m_s, est.q_ned_frd, est.rate_frd_rad_s, self._yaw[0],
                            self._yaw[1], first, value, new_mode, dt, self._C, self._G, self._st)

    def _constants(self, model: VehicleModel) -> list[float]:
        """The kernel's constants ``C`` (slots in ``tfl.kernels``)."""
        cfg, wf = self.cfg, self.cfg.motion_filter_rad_s
        K = self._drag or (0.0, 0.0, 0.0)
        C = [self._m, self._g, self._tmin, self._tmax, self._tau_r if cfg.rotor_lag_compensation else 0.0,
             cfg.transverse_clip_m, cfg.entry_filter_rad_s, wf, cfg.disturbance_observer_rad_s,
             cfg.disturbance_limit_m_s2, 0.0 if self._drag is None else 1.0, *K, *self._ecoef,
             *self._fcoef[2], *self._fcoef[3], *self._fcoef[4], wf ** 2, wf ** 3, wf ** 4,
             *(x for row in self._J for x in row), *(x for row in self._Jinv for x in row),
             cfg.tube_radius_m, cfg.singular_tilt_rad, G_MARGIN, float(len(self._mix))]
        assert len(C) == tk.C_MIX
        for row in self._mix:
            C += row
        for lo, hi in self._rotor_lim:
            C += (lo, hi)
        return [float(x) for x in C]

    def _chains(self) -> list[list[float]]:
        """The kernel's chain gains ``G``: transverse, point, speed, acceleration, yaw."""
        rows = []
        for g, lim in ((self._gx, self._xlim), *((self._gmode[m], self._mlim[m]) for m in _FIRST), (self._gyaw, self._ylim)):
            pad = (0.0,) * (5 - len(g.k))
            rows.append([float(len(g.k)), 1.0 if g.integral else 0.0, g.integral_limit, *g.k, *pad,
                         *g.ratio, *pad, *lim, *pad])
        return rows

    # ------------------------------------------------------------------ state (in ``_st``)
    def _slot(i: int):  # type: ignore[misc]  # a property over one slot of the kernel state
        return property(lambda self: float(self._st[i]), lambda self, x: self._st.__setitem__(i, x))

    _z1, _z2 = _slot(tk.Z1), _slot(tk.Z2)
    _ix1, _ix2, _ieta, _iyaw = _slot(tk.IX1), _slot(tk.IX2), _slot(tk.IETA), _slot(tk.IYAW)
    del _slot

    @property
    def _dhat(self) -> tuple[float, float, float]:
        """The disturbance observer's d̂, NED m/s²."""
        return tuple(float(x) for x in self._st[tk.DHAT:tk.DHAT + 3])  # type: ignore[return-value]

    @_dhat.setter
    def _dhat(self, d) -> None:
        self._st[tk.DHAT:tk.DHAT + 3] = d

    def _restart_observer(self) -> None:
        self._st[tk.VHAT_OK] = 0.0  # v̂ restarts at the next step's velocity (keeping d̂)

    def _restart_entry(self) -> None:
        self._st[tk.XREF_OK] = 0.0  # ξ* re-seeded at the vehicle's offset at the next step

    def _reset(self, thrust_n: float) -> None:
        self._z1 = min(max(thrust_n, self._tmin), self._tmax)
        self._z2 = 0.0
        self._lam: float | None = None
        self._path: Any = None  # the curve of the last step
        self._ix1 = self._ix2 = self._ieta = self._iyaw = 0.0
        self._restart_entry()  # transverse entry references, (ξⱼ, ξ̇ⱼ, ξ̈ⱼ, ξ⃛ⱼ)
        self._restart_observer()  # disturbance observer: velocity, NED m/s
        self._dhat = (0.0, 0.0, 0.0)  # and the acceleration the model misses, NED m/s²
        self._dhat_seeded = not self.cfg.observer_seed_at_trim  # ``observer_seed_at_trim``
        # the newest fix's time seen and the end of the observer's hold (µs), from this
        # engagement on: steps missed while another controller flew are not a fix gap
        self._fix_seen_us: int | None = None
        self._obs_hold_end_us = 0
        self._mode: MotionMode | None = None  # the prefilter (``_st``) starts on a new mode
        self._engaged = False
        self._last_t_us: int | None = None

    def engage(self, t_us: int, est: StateEstimate, thrust_n: float) -> None:
        """Bumpless start: ζ₁ = the thrust handed over (hover thrust if it is too small)."""
        self.last_output()  # the last step's message, from the state it left
        if not thrust_n >= self._tmin:
            r22 = 1.0 - 2.0 * (est.q_ned_frd[1] ** 2 + est.q_ned_frd[2] ** 2)
            thrust_n = self._weight / max(r22, 0.5)
        self._reset(thrust_n)
        self._last_t_us = t_us

    # ------------------------------------------------------------------ disturbance observer
    def _model_accel(self, v, R) -> tuple[float, float, float]:
        """The model's acceleration at thrust ζ₁, NED (``tfl.kernels.model_accel``)."""
        K = self._drag
        return tk.model_accel(self._z1, self._m, self._g, K is not None, K or (0.0, 0.0, 0.0), v, R)

    def _seed_observer(self, est: StateEstimate, R) -> None:
        """``observer_seed_at_trim``: d̂ = −a_model, once, at the first engaged step in the air
        (on the ground the model's missing acceleration is the ground's reaction)."""
        self._dhat_seeded = True
        if self.cfg.disturbance_observer_rad_s <= 0.0 or est.pos_ned_m[2] > -_GROUND_Z_M:
            return
        lim = self.cfg.disturbance_limit_m_s2
        self._dhat = tuple(min(max(-a, -lim), lim) for a in self._model_accel(est.vel_ned_m_s, R))

    # ------------------------------------------------------------------ fallbacks
    def _hold(self, est: StateEstimate, status: ControlStatus, reason: str,
              keep_entry: bool = False) -> ControlOutput:
        """Level attitude at the current heading, hover thrust: what we do when TFL cannot act.

        ``keep_entry``: keep the transverse entry reference ξ* for the re-entry (a hold for an
        invalid estimate, see ``step``); otherwise TFL re-enters from wherever the hold left it.

        At home altitude (z within 15 cm of the ground, not climbing) and not engaged, it idles
        instead: hover thrust on the ground only makes the vehicle hop and skid.
        """
        if (status is ControlStatus.CANNOT_ENGAGE and est.pos_ned_m[2] > -_GROUND_Z_M
                and est.vel_ned_m_s[2] > -0.1):
            self._z1, self._z2 = min(max(self._weight, self._tmin), self._tmax), 0.0  # start at hover on engaging
            return ControlOutput(wrench=WrenchCommand(thrust_n=0.0, torque_frd_n_m=(0.0, 0.0, 0.0)),
                                 status=status, reason=reason + " (on the ground: idle)")
        q = est.q_ned_frd
        qd = quat_from_euler(0.0, 0.0, est.yaw_rad)
        qe = quat_mul((qd[0], -qd[1], -qd[2], -qd[3]), q)
        sgn = 2.0 if qe[0] >= 0.0 else -2.0
        w = est.rate_frd_rad_s
        a = [-(self._hold_kp * sgn * qe[i + 1] + self._hold_kd * w[i]) for i in range(3)]
        J = self._J
        tau = (J[0][0] * a[0] + J[0][1] * a[1] + J[0][2] * a[2],
               J[1][0] * a[0] + J[1][1] * a[1] + J[1][2] * a[2],
               J[2][0] * a[0] + J[2][1] * a[1] + J[2][2] * a[2])
        r22 = 1.0 - 2.0 * (q[1] * q[1] + q[2] * q[2])
        # hover thrust, with vertical-speed damping so the hold neither climbs nor sinks away
        thrust = self._m * (self._g + _HOLD_KV * est.vel_ned_m_s[2]) / max(r22, 0.5)
        thrust = min(max(thrust, self._tmin), self._tmax)
        self._z1, self._z2 = min(max(thrust, self._tmin), self._tmax), 0.0
        if not keep_entry:
            self._restart_entry()  # wherever the hold leaves it, TFL re-enters from there
        self._restart_observer()  # the hold's thrust is not ζ₁: the observer restarts (keeping d̂)
        return ControlOutput(wrench=WrenchCommand(thrust_n=thrust, torque_frd_n_m=tau),
                             status=status, reason=reason)

    # ------------------------------------------------------------------ step
    def step(self, t_us: int, est: StateEstimate, ref: object) -> ControlOutput:
        self.step_wrench(t_us, est, ref)
        return self.last_output()

    def step_wrench(self, t_us: int, est: StateEstimate, ref: object) -> tuple[float, float, float, float]:
        """:meth:`step` without building its message (the flight stack's per-tick entry):
        ``(thrust, τx, τy, τz)`` as floats; :meth:`last_output` builds the message when read."""
        out = self._last = self._step(t_us, est, ref)
        if out is None:  # the kernel flew the step
            r = self._r
            return r[2], r[3], r[4], r[5]
        w = out.wrench
        tq = w.torque_frd_n_m
        return w.thrust_n, tq[0], tq[1], tq[2]

    def _step(self, t_us: int, est: StateEstimate, ref: object) -> ControlOutput | None:
        """One step: its message, or None where the kernel flew it (``_flew``)."""
        if not isinstance(ref, PathReference):
            return self._hold(est, ControlStatus.CANNOT_ENGAGE, "tfl needs a PathReference")
        if not (est.attitude_valid and est.position_valid):
            # Kept ξ* (not the paper's: it has no estimator): a fix lost past the estimator's
            # timeout comes back with the estimate off by the drift, 1–1.5 m on GPS for ~0.3 s.
            # Re-seeded there, ξ* pulled the vehicle to the bad offset and held it there for
            # seconds (1.4 m true error after a 1 s dropout); kept, the jump is an error that
            # the nested clips turn into a bounded approach, and the estimate settles first.
            self._engaged = False
            return self._hold(est, ControlStatus.CANNOT_ENGAGE, "no valid attitude/position estimate",
                              keep_entry=self.cfg.entry_kept_on_fix_loss and self._st[tk.XREF_OK] > 0.5)
        dt = self.dt_s
        if self._last_t_us is not None and t_us > self._last_t_us:
            dt = min(max((t_us - self._last_t_us) * 1e-6, 0.2 * self.dt_s), 5.0 * self.dt_s)
        self._last_t_us = t_us
        gap = self._fix_gap_us
        if gap is not None:  # ``observer_fix_hold_s``: d̂ kept, v̂ at the estimate while held
            t_fix = est.pos_meas_t_us
            if t_fix != self._fix_seen_us:  # a new fix: the first after a dropout?
                if self._fix_seen_us is not None and t_fix - self._fix_seen_us > gap:
                    self._obs_hold_end_us = t_us + self._fix_hold_us
                self._fix_seen_us = t_fix
            if t_us < self._obs_hold_end_us or (self._hold_dead_reckoning and t_us - t_fix > gap):
                self._restart_observer()
        cfg, path = self.cfg, ref.path
        if self._engaged and self._lam is not None and path is self._path and self._dhat_seeded:
            # engaged, with a warm start: the projection and its guards are the kernel's
            # (``tfl.kernels.tfl_step``, warm); where they trip it changes nothing, and the rest
            # of this step decides
            if ref.yaw is not self._yaw_cmd:
                self._load_yaw(ref.yaw)
            if ref.motion is not self._motion_cmd:
                self._load_motion(ref.motion)
            mode, value = self._motion_const or ref.motion_at(t_us * 1e-6)
            first = 1 if mode is _SPEED else 0 if mode is _POINT else 2
            r = self._run(path, self._lam, 0.0, 0.0, False, True, est, first, float(value), mode is not self._mode, dt)
            if r[0] != tk.BAIL:
                self._mode = mode
                self._lam = r[tk.RESULT_LEN]
                return self._flew(est, r, mode, value, None)
        if path is not self._path:  # a new curve (e.g. the next mission piece): λ of the old
            self._path, self._lam, self._mode = path, None, None  # one means nothing here
            self._restart_entry()
            self._load_path(path)
        if ref.yaw is not self._yaw_cmd:
            self._load_yaw(ref.yaw)
        p = est.pos_ned_m
        R = quat_to_dcm(est.q_ned_frd)
        tilt = math.acos(max(-1.0, min(1.0, R[2][2])))
        ok = False
        if self._lam is not None:  # warm start: the compiled Newton, no objects
            lam, dist, g_lam, ok, sp2 = self._newton(self._data, p[0], p[1], p[2], self._lam, 12)
        if ok:
            why_out = tube_reason(g_lam, sp2, dist, cfg.tube_radius_m)
        else:  # no warm start, or it failed: the global search
            proj = project(path, p, self._lam, tube_radius_m=cfg.tube_radius_m)
            lam, dist, g_lam, why_out = proj.lam, proj.dist_m, proj.g_lam, proj.reason
            sp = path.derivs(lam, 1)[1]
            sp2 = sp[0] * sp[0] + sp[1] * sp[1] + sp[2] * sp[2]
        if not self._engaged:
            why = ""
            if why_out or dist > cfg.engage_max_dist_m:
                why = why_out or f"{dist:.2f} m from the path (limit {cfg.engage_max_dist_m:.2f} m)"
            elif tilt > cfg.engage_max_tilt_rad:
                why = f"tilt {tilt:.2f} rad above {cfg.engage_max_tilt_rad:.2f} rad"
            if why:
                self._lam = None
                return self._hold(est, ControlStatus.CANNOT_ENGAGE, why)
            self._engaged = True
        if tilt > cfg.singular_tilt_rad:
            return self._hold(est, ControlStatus.DEGRADED, f"tilt {tilt:.2f} rad near the singular attitude")
        if g_lam <= G_MARGIN * sp2:
            self._lam = None
            return self._hold(est, ControlStatus.DEGRADED, why_out)
        self._lam = lam
        if not self._dhat_seeded:
            self._seed_observer(est, R)
        if ref.motion is not self._motion_cmd:
            self._load_motion(ref.motion)
        mode, value = self._motion_const or ref.motion_at(t_us * 1e-6)
        first = _FIRST[mode]  # η₁ chain: POINT from η₁₁, SPEED from η₁₂, ACCEL from η₁₃
        new_mode = mode is not self._mode  # (re)start the prefilter where the vehicle is: bumpless
        self._mode = mode
        if mode is MotionMode.SPEED and not path.closed:  # stop past the ends of an open path
            lo, hi = path.param_range
            if (lam >= hi and value > 0.0) or (lam <= lo and value < 0.0):
                value = 0.0
        # The rest is ``tfl.kernels.laws``: the outputs (``outputs``), the auxiliary laws
        # (18)–(20) and the feedback (17), rotor feasibility, integrators and the observer.
        # Transverse (18) acts on the error to an entry reference ξⱼ* (``entry_filter_rad_s``):
        # seeded at the vehicle's offset ξⱼ (at rest), so the offset's error starts at zero,
        # and driven to the path by (s + w)⁴ with ξⱼ*⁽⁴⁾ fed forward: the error dynamics keep
        # the designed poles, and the vehicle approaches at the filter's pace, not the loop's.
        # The rates ξ̇ⱼ … are the loop's to remove: seeded too, a climb at the take-off hand-over
        # coasted the slow reference (and the vehicle) 0.7 m above the path. Along the path
        # (19) behind a reference prefilter (s + w)ⁿ: a step in s_ref, v_ref or a_ref becomes a
        # smooth reference with derivatives, fed forward; w = 0 is the paper's law on the raw
        # reference. Rotor feasibility, every step: u is affine in v, so the auxiliary inputs
        # are scaled v → αv (α ∈ [0, 1], the largest that keeps every rotor in its limits)
        # instead of letting the allocation clip whatever it gets. ∫ξ integrates the clipped
        # error also beyond the clip: frozen there, a disturbance that pushes the vehicle past
        # the clip would win for good (the P term is capped).
        r = self._run(path, lam, g_lam, dist, bool(why_out), False, est, first, float(value), new_mode, dt)
        return self._flew(est, r, mode, value, why_out)

    def _flew(self, est: StateEstimate, r: tuple, mode: MotionMode, value: float,
              why_out: str | None) -> ControlOutput | None:
        """The kernel's result ``r`` kept for :meth:`last_output` (None), or the hold a singular
        D asks for. ``why_out`` None: the warm step's (the message derives it from ``r``)."""
        if r[0] == tk.SINGULAR:
            return self._hold(est, ControlStatus.DEGRADED, "decoupling matrix singular")
        self._r, self._pending = r, (mode, value, why_out)
        return None

    def last_output(self) -> ControlOutput:
        """The last step's message: built from the kernel's result on first read."""
        out = self._last
        if out is None:
            out = self._last = self._output(self._r, *self._pending)
        return out

    def _output(self, r: tuple, mode: MotionMode, value: float, why_out: str | None) -> ControlOutput:
        """The ControlOutput of a step from the kernel's result ``r`` (``laws``)."""
        code = int(r[0])
        lam, dist = r[tk.RESULT_LEN], r[tk.RESULT_LEN + 1]
        if why_out is None:  # the warm step's: as the full step derives them
            lo, hi = self._range
            if mode is _SPEED and not self._path.closed and ((lam >= hi and value > 0.0) or (lam <= lo and value < 0.0)):
                value = 0.0
            why_out = ""
            if code == tk.DEGRADED:
                why_out = tube_reason(r[tk.RESULT_LEN + 2], r[tk.RESULT_LEN + 3], dist, self.cfg.tube_radius_m)
        status, reason = _STATUS[code], ""
        if code == tk.SATURATED_ROTORS:
            reason = f"rotor limits: auxiliary inputs scaled by {r[1]:.2f}"
        elif code == tk.SATURATED_THRUST:
            reason = "collective thrust at its limit"
        elif code == tk.DEGRADED:
            reason = why_out
        thrust, tau = r[2], (r[3], r[4], r[5])
        eta11, eta12, psi, f = r[8], r[9], r[11], r[12]
        ref_speed = value if mode is MotionMode.SPEED else 0.0
        signals = (
            ("eta11_lambda_m", eta11), ("eta11_ref_m", value if mode is MotionMode.POINT else eta11),
            ("eta12_speed_m_s", eta12), ("eta12_ref_m_s", ref_speed if mode is MotionMode.SPEED else eta12),
            ("eta21_yaw_rad", psi), ("eta21_ref_rad", f),
            ("xi_transverse_1_m", r[6]), ("xi_transverse_2_m", r[7]),
            ("zeta1_thrust_n", self._z1), ("zeta2_thrust_rate_n_s", self._z2),
            ("path_param", lam), ("path_dist_m", dist), ("eta12_ref_shaped_m_s", r[13]),
            ("eta13_accel_m_s2", r[10]),
        )
        sig = (r[14], r[15], r[16])
        target = FlatReference(pos_ned_m=sig, yaw_rad=f)
        return ControlOutput(wrench=WrenchCommand(thrust_n=thrust, torque_frd_n_m=tau), status=status,
                             reason=reason, target=target, signals=signals)
