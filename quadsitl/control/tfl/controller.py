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
"""

from __future__ import annotations

import math

import numpy as np

from firmware_sim.rotations import quat_from_euler, quat_mul, quat_to_dcm
from mission.flat_reference import FlatReference
from mission.paths.path_reference import MotionMode, PathReference
from mission.paths.projection import G_MARGIN, project, tube_reason
from quadsitl.control.base import ControlOutput, ControlStatus, WrenchCommand
from quadsitl.control.model import VehicleModel
from quadsitl.control.tfl.config import ChainGains, TflConfig, chain_gains, nested_feedback
from quadsitl.control.path_kernels import kernel_arrays_or_data
from quadsitl.control.tfl.kernels import kernels
from quadsitl.control.tfl.outputs import yaw_code
from quadsitl.estimation.estimate import StateEstimate

_FIRST = {MotionMode.POINT: 0, MotionMode.SPEED: 1, MotionMode.ACCEL: 2}
_HOLD_WN, _HOLD_ZETA, _HOLD_KV = 4.0, 0.8, 2.0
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
        a_max = cfg.integral_accel_limit_m_s2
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
        # the per-tick arithmetic (``tfl.kernels``): compiled here, at set-up, or the Python kernels
        self._measure, self._solve4, self._newton = kernels()
        self._yaw_cmd: object | None = None  # the yaw command of the last ref, and its kernel form
        self._yaw: tuple = (0, (0.0, 0.0, 0.0, 0.0))
        self._data: tuple = ()  # the path's data for the kernels (``kernel_arrays_or_data``)
        self._reset(model.weight_n)

    # ------------------------------------------------------------------ state
    def _reset(self, thrust_n: float) -> None:
        self._z1 = min(max(thrust_n, self._tmin), self._tmax)
        self._z2 = 0.0
        self._lam: float | None = None
        self._path: object | None = None
        self._ix1 = self._ix2 = self._ieta = self._iyaw = 0.0
        self._xref: list[list[float]] | None = None  # transverse entry references, (ξⱼ, ξ̇ⱼ, ξ̈ⱼ, ξ⃛ⱼ)
        self._vhat: list[float] | None = None  # disturbance observer: velocity, NED m/s
        self._dhat = [0.0, 0.0, 0.0]  # and the acceleration the model misses, NED m/s²
        self._dhat_seeded = not self.cfg.observer_seed_at_trim  # ``observer_seed_at_trim``
        self._mode: MotionMode | None = None
        self._filt: list[float] = []
        self._engaged = False
        self._last_t_us: int | None = None

    def engage(self, t_us: int, est: StateEstimate, thrust_n: float) -> None:
        """Bumpless start: ζ₁ = the thrust handed over (hover thrust if it is too small)."""
        if not thrust_n >= self._tmin:
            r22 = 1.0 - 2.0 * (est.q_ned_frd[1] ** 2 + est.q_ned_frd[2] ** 2)
            thrust_n = self._weight / max(r22, 0.5)
        self._reset(thrust_n)
        self._last_t_us = t_us

    # ------------------------------------------------------------------ disturbance observer
    def _model_accel(self, v, R) -> list[float]:
        """The model's acceleration at thrust ζ₁, NED: g e₃ − (ζ₁/m) b₃ − R K Rᵀ v."""
        tm = self._z1 / self._m
        a = [-tm * R[0][2], -tm * R[1][2], self._g - tm * R[2][2]]
        K = self._drag
        if K is not None:  # − R K Rᵀ v
            vb = [R[0][k] * v[0] + R[1][k] * v[1] + R[2][k] * v[2] for k in range(3)]
            for i in range(3):
                a[i] -= R[i][0] * K[0] * vb[0] + R[i][1] * K[1] * vb[1] + R[i][2] * K[2] * vb[2]
        return a

    def _seed_observer(self, est: StateEstimate, R) -> None:
        """``observer_seed_at_trim``: d̂ = −a_model, once, at the first engaged step in the air
        (on the ground the model's missing acceleration is the ground's reaction)."""
        self._dhat_seeded = True
        if self.cfg.disturbance_observer_rad_s <= 0.0 or est.pos_ned_m[2] > -_GROUND_Z_M:
            return
        lim = self.cfg.disturbance_limit_m_s2
        self._dhat = [min(max(-a, -lim), lim) for a in self._model_accel(est.vel_ned_m_s, R)]

    def _observe(self, est: StateEstimate, R, dt: float) -> None:
        """One step of the extended-state observer (``disturbance_observer_rad_s``), with the
        thrust ζ₁ this step asked for (the rotor-lag lead makes the rotors deliver it)."""
        wo = self.cfg.disturbance_observer_rad_s
        v = est.vel_ned_m_s
        if wo <= 0.0:
            return
        if self._vhat is None:
            self._vhat = list(v)
            return
        a = self._model_accel(v, R)
        lim = self.cfg.disturbance_limit_m_s2
        vh, dh = self._vhat, self._dhat
        for i in range(3):
            r = v[i] - vh[i]
            vh[i] += (a[i] + dh[i] + 2.0 * wo * r) * dt
            dh[i] = min(max(dh[i] + wo * wo * r * dt, -lim), lim)

    # ------------------------------------------------------------------ rotor feasibility
    def _rotor_thrusts(self, thrust: float, u) -> list[float]:
        return [row[0] * thrust + row[1] * u[1] + row[2] * u[2] + row[3] * u[3] for row in self._mix]

    def _feasible(self, f) -> bool:
        return all(lo - 1e-9 <= x <= hi + 1e-9 for x, (lo, hi) in zip(f, self._rotor_lim))

    def _max_alpha(self, f0, f1) -> float:
        """Largest α ∈ [0, 1] with f0 + α(f1 − f0) inside every rotor's limits (0 if none)."""
        alpha = 1.0
        for a, b, (lo, hi) in zip(f0, f1, self._rotor_lim):
            d = b - a
            if d > 0.0 and b > hi:
                alpha = min(alpha, max(0.0, (hi - a) / d))
            elif d < 0.0 and b < lo:
                alpha = min(alpha, max(0.0, (lo - a) / d))
        return alpha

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
            self._xref = None  # wherever the hold leaves it, TFL re-enters from there
        self._vhat = None  # the hold's thrust is not ζ₁: the observer restarts (keeping d̂)
        return ControlOutput(wrench=WrenchCommand(thrust_n=thrust, torque_frd_n_m=tau),
                             status=status, reason=reason)

    # ------------------------------------------------------------------ step
    def step(self, t_us: int, est: StateEstimate, ref: object) -> ControlOutput:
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
                              keep_entry=self.cfg.entry_kept_on_fix_loss and self._xref is not None)
        dt = self.dt_s
        if self._last_t_us is not None and t_us > self._last_t_us:
            dt = min(max((t_us - self._last_t_us) * 1e-6, 0.2 * self.dt_s), 5.0 * self.dt_s)
        self._last_t_us = t_us
        cfg, path = self.cfg, ref.path
        if path is not self._path:  # a new curve (e.g. the next mission piece): λ of the old
            self._path, self._lam, self._mode = path, None, None  # one means nothing here
            self._xref = None
            self._data = kernel_arrays_or_data(path)
        if ref.yaw is not self._yaw_cmd:
            self._yaw_cmd, self._yaw = ref.yaw, yaw_code(ref.yaw)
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
        K, dh = self._drag, self._dhat
        (xi1, xi2, eta1, eta2, lf4, D, extra), sig = self._measure(
            self._data, path.unit_speed, lam, g_lam, p, est.vel_ned_m_s, R, est.rate_frd_rad_s,
            self._z1, self._z2, self._m, self._g, self._J, self._Jinv, self._yaw[0], self._yaw[1],
            K is not None, K or (0.0, 0.0, 0.0), cfg.disturbance_observer_rad_s > 0.0, (dh[0], dh[1], dh[2]))
        mode, value = ref.motion_at(t_us * 1e-6)
        first = _FIRST[mode]  # η₁ chain: POINT from η₁₁, SPEED from η₁₂, ACCEL from η₁₃
        if mode is not self._mode:  # (re)start the prefilter where the vehicle is: bumpless
            self._mode, self._ieta = mode, 0.0
            self._filt = list(eta1[first:])
        if mode is MotionMode.SPEED and not path.closed:  # stop past the ends of an open path
            lo, hi = path.param_range
            if (lam >= hi and value > 0.0) or (lam <= lo and value < 0.0):
                value = 0.0
        # ---- auxiliary controllers (eqs. 18–20)
        # Transverse (18) on the error to an entry reference ξⱼ* (``entry_filter_rad_s``):
        # seeded at the vehicle's offset ξⱼ (at rest), so the offset's error starts at zero,
        # and driven to the path by (s + w)⁴ with ξⱼ*⁽⁴⁾ fed forward: the error dynamics keep
        # the designed poles, and the vehicle approaches at the filter's pace, not the loop's.
        # The rates ξ̇ⱼ … are the loop's to remove: seeded too, a climb at the take-off hand-over
        # coasted the slow reference (and the vehicle) 0.7 m above the path.
        clip = cfg.transverse_clip_m
        gx, xlim = self._gx, self._xlim
        we = cfg.entry_filter_rad_s
        xref = self._xref
        if xref is None:
            xref = self._xref = [[xi1[0] if we > 0.0 else 0.0, 0.0, 0.0, 0.0],
                                 [xi2[0] if we > 0.0 else 0.0, 0.0, 0.0, 0.0]]
        ec = self._ecoef
        v = [0.0] * 4
        xtop = [0.0, 0.0]
        xerr = [0.0, 0.0]
        for j, (xi, integ) in enumerate(((xi1, self._ix1), (xi2, self._ix2))):
            r = xref[j]
            if we > 0.0:
                xtop[j] = -sum(c * x for c, x in zip(ec, r))
            e0 = min(max(xi[0] - r[0], -clip), clip)
            xerr[j] = e0
            errs = (e0, xi[1] - r[1], xi[2] - r[2], xi[3] - r[3])
            vj, _ = nested_feedback(gx, (integ,) + errs if gx.integral else errs, xlim)
            v[j] = xtop[j] + vj
        # Along the path (eq. 19) behind a reference prefilter (s + w)ⁿ: a step in s_ref, v_ref
        # or a_ref becomes a smooth reference with derivatives, fed forward; w = 0 is the
        # paper's law on the raw reference.
        ge = self._gmode[mode]
        filt = self._filt
        n = len(filt)
        wf = cfg.motion_filter_rad_s
        if wf > 0.0:
            top = wf ** n * value - sum(c * x for c, x in zip(self._fcoef[n], filt))
            refs = filt
        else:
            top, refs = 0.0, [value] + [0.0] * (n - 1)
        err = [eta1[first + i] - refs[i] for i in range(n)]
        v2, _ = nested_feedback(ge, [self._ieta] + err if ge.integral else err, self._mlim[mode])
        v[2] = top + v2
        gy = self._gyaw
        yerr = (eta2[0], eta2[1])
        v[3], _ = nested_feedback(gy, (self._iyaw,) + yerr if gy.integral else yerr, self._ylim)
        # ---- feedback (17)
        solved, u = self._solve4(D, (v[0] - lf4[0], v[1] - lf4[1], v[2] - lf4[2], v[3] - lf4[3]))
        if not solved:
            return self._hold(est, ControlStatus.DEGRADED, "decoupling matrix singular")
        thrust = self._z1 + (self._tau_r * self._z2 if cfg.rotor_lag_compensation else 0.0)
        status, reason = ControlStatus.OK, ""
        f_full = self._rotor_thrusts(thrust, u)
        if not self._feasible(f_full):
            # Rotor feasibility, every step: u is affine in v, so scale the auxiliary inputs
            # v → αv (α ∈ [0, 1], the largest that keeps every rotor in its limits) instead
            # of letting the allocation clip whatever it gets.
            _, u0 = self._solve4(D, (-lf4[0], -lf4[1], -lf4[2], -lf4[3]))
            f0 = self._rotor_thrusts(thrust, u0)
            alpha = self._max_alpha(f0, f_full)
            u = [a + alpha * (b - a) for a, b in zip(u0, u)]
            status = ControlStatus.SATURATED
            reason = f"rotor limits: auxiliary inputs scaled by {alpha:.2f}"
        tau = (u[1], u[2], u[3])
        if why_out and status is ControlStatus.OK:
            status, reason = ControlStatus.DEGRADED, why_out
        # ---- integrators (frozen while saturated: anti-windup) and the dynamic extension (7)
        if status is ControlStatus.OK:
            # ∫ξ integrates the clipped error also beyond the clip: frozen there, a disturbance
            # that pushes the vehicle past the clip would win for good (the P term is capped)
            lim = self._gx.integral_limit
            self._ix1 = min(max(self._ix1 + xerr[0] * dt, -lim), lim)
            self._ix2 = min(max(self._ix2 + xerr[1] * dt, -lim), lim)
            lim = ge.integral_limit
            self._ieta = min(max(self._ieta + err[0] * dt, -lim), lim)
            lim = gy.integral_limit
            self._iyaw = min(max(self._iyaw + eta2[0] * dt, -lim), lim)
        if wf > 0.0:
            for i in range(n - 1):
                filt[i] += filt[i + 1] * dt
            filt[n - 1] += top * dt
        if we > 0.0:
            for j in range(2):
                r = xref[j]
                r[0] += r[1] * dt
                r[1] += r[2] * dt
                r[2] += r[3] * dt
                r[3] += xtop[j] * dt
        z1 = self._z1 + self._z2 * dt + 0.5 * u[0] * dt * dt
        z2 = self._z2 + u[0] * dt
        if z1 < self._tmin or z1 > self._tmax:
            z1 = min(max(z1, self._tmin), self._tmax)
            z2 = 0.0
            if status is ControlStatus.OK:
                status, reason = ControlStatus.SATURATED, "collective thrust at its limit"
        self._observe(est, R, dt)
        self._z1, self._z2 = z1, z2
        psi, f = extra[0], extra[1]
        ref_speed = value if mode is MotionMode.SPEED else 0.0
        shaped = refs[1 - first] if first <= 1 else eta1[1]  # the prefiltered speed reference
        signals = (
            ("eta11_lambda_m", eta1[0]), ("eta11_ref_m", value if mode is MotionMode.POINT else eta1[0]),
            ("eta12_speed_m_s", eta1[1]), ("eta12_ref_m_s", ref_speed if mode is MotionMode.SPEED else eta1[1]),
            ("eta21_yaw_rad", psi), ("eta21_ref_rad", f),
            ("xi_transverse_1_m", xi1[0]), ("xi_transverse_2_m", xi2[0]),
            ("zeta1_thrust_n", self._z1), ("zeta2_thrust_rate_n_s", self._z2),
            ("path_param", lam), ("path_dist_m", dist), ("eta12_ref_shaped_m_s", shaped),
            ("eta13_accel_m_s2", eta1[2]),
        )
        target = FlatReference(pos_ned_m=sig, yaw_rad=f)
        return ControlOutput(wrench=WrenchCommand(thrust_n=thrust, torque_frd_n_m=tau), status=status,
                             reason=reason, target=target, signals=signals)
