"""The baseline: a cascaded PID position controller in PX4's style.

Frames and units: NED world, FRD body, SI units. Gains are in accelerations, so one set of
defaults suits vehicles of different size: the velocity loop outputs m/s², the rate loop
rad/s², and the wrench is ``torque = I α + ω × I ω`` with the model's inertia tensor.

Cascade (as PX4's ``mc_pos_control`` + ``mc_att_control`` + ``mc_rate_control``):

1. Position P: ``v_sp = K_p (p_ref − p) + v_ref`` (feed-forward), limited horizontally and
   up/down separately.
2. Velocity PID: ``a_sp = K_p e_v + ∫K_i e_v − K_d v̇ + a_ref``, derivative on the
   (low-passed) measured acceleration, never on the error (no kick on setpoint jumps).
3. Thrust vector ``F = m (a_sp − g)``: vertical priority — the vertical component is clamped
   to the thrust range first, then the horizontal one to the tilt limit and to what the
   remaining thrust allows. Anti-windup: vertical integration stops when the thrust limit
   is active in the direction of the error; horizontally PX4's tracking anti-reset-windup
   (the integrator is fed the error minus 2/K_p times the unachieved acceleration).
4. Attitude P on the quaternion error, PX4's reduced attitude first: the desired body z is
   reached by the shortest rotation, and yaw is blended in with weight
   ``K_yaw / K_roll-pitch``, so a yaw error never costs tilt (Brescianini, Hehn & D'Andrea,
   "Nonlinear quadrocopter attitude control", ETH 2013, as implemented in PX4's
   ``AttitudeControl``). Yaw-rate feed-forward from the reference.
5. Body-rate PID: ``α = K_p e_ω + ∫K_i e_ω − K_d ω̇`` (derivative on measurement, low-passed;
   integrators clamped), plus the yaw-acceleration feed-forward.

Without a position fix (``est.position_valid`` false) the horizontal loops hold the vehicle
level (status DEGRADED) and only the vertical loop flies, on the barometric altitude.

A ``PathReference`` (TFL's reference) is flown by tracking its projection with feed-forward
(``pid_path``), so the baseline can be compared with TFL on the same path.

``engage`` is bumpless: the vertical velocity integrator is set so the first step commands
the collective thrust the vehicle already has (within the integrator limit).

All of ``step`` is plain float arithmetic (see STYLE.md, hot loop).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping

from mission.flat_reference import FlatReference
from qsconfig import from_mapping
from quadsitl.control.allocation import Allocator
from quadsitl.control.base import ControlOutput, ControlStatus, WrenchCommand
from quadsitl.control.model import VehicleModel
from quadsitl.control.pid_config import PidConfig
from quadsitl.control.pid_path import PathTracker
from quadsitl.estimation.estimate import StateEstimate

__all__ = ["PidConfig", "PidController", "make"]


def make(model: VehicleModel, cfg: Mapping[str, object], dt_s: float) -> PidController:
    """Build the baseline from the scenario's ``controller_profile:`` mapping (may be empty)."""
    return PidController(model, from_mapping(PidConfig, cfg, "controller_profile"), dt_s)


def _lpf_alpha(cutoff_hz: float, dt_s: float) -> float:
    return 1.0 - math.exp(-2.0 * math.pi * cutoff_hz * dt_s)


class PidController:
    name = "pid"

    def __init__(self, model: VehicleModel, cfg: PidConfig, dt_s: float) -> None:
        if not dt_s > 0.0:
            raise ValueError("dt_s: must be > 0")
        self.model = model
        self.authority_rad_s2 = _roll_pitch_authority(model)
        self.gain_scale = 1.0
        if cfg.auto_scale and self.authority_rad_s2 < cfg.authority_ref_rad_s2:
            k = math.sqrt(self.authority_rad_s2 / cfg.authority_ref_rad_s2)
            self.gain_scale = k
            cfg = dataclasses.replace(
                cfg,
                pos_p_xy=cfg.pos_p_xy * k, vel_p_xy=cfg.vel_p_xy * k, vel_i_xy=cfg.vel_i_xy * k * k,
                att_p_roll=cfg.att_p_roll * k, att_p_pitch=cfg.att_p_pitch * k,
                att_p_yaw=cfg.att_p_yaw * k, rate_p_rp=cfg.rate_p_rp * k,
                rate_i_rp=cfg.rate_i_rp * k * k, rate_p_yaw=cfg.rate_p_yaw * k,
                rate_i_yaw=cfg.rate_i_yaw * k * k,
                rate_max_rp_rad_s=cfg.rate_max_rp_rad_s * k, rate_max_yaw_rad_s=cfg.rate_max_yaw_rad_s * k,
                brake_acc_xy_m_s2=cfg.brake_acc_xy_m_s2 * k,
            )
        self.cfg = cfg
        self.dt_s = dt_s
        self._m = model.mass_kg
        self._g = model.gravity_m_s2
        (self._i00, self._i01, self._i02), (self._i10, self._i11, self._i12), (
            self._i20, self._i21, self._i22) = model.inertia_kg_m2
        tilt = model.max_tilt_rad if cfg.tilt_max_deg is None else math.radians(cfg.tilt_max_deg)
        self.tilt_max_rad = tilt
        self._tan_tilt = math.tan(tilt)
        self.thrust_min_n = cfg.thrust_min_frac * model.max_total_thrust_n
        self.thrust_max_n = cfg.thrust_max_frac * model.max_total_thrust_n
        kp_rp = 0.5 * (cfg.att_p_roll + cfg.att_p_pitch)
        self._att_p = (cfg.att_p_roll, cfg.att_p_pitch, kp_rp)
        self._yaw_w = min(1.0, max(0.0, cfg.att_p_yaw / kp_rp))
        self._arw_xy = 2.0 / cfg.vel_p_xy
        # square-root controller: linear below e_lin = a / k², where both branches meet in
        # value and slope
        self._sqrt_lin_xy = cfg.brake_acc_xy_m_s2 / (cfg.pos_p_xy * cfg.pos_p_xy)
        self._sqrt_lin_xy2 = self._sqrt_lin_xy * self._sqrt_lin_xy
        self._sqrt_lin_z = cfg.brake_acc_z_m_s2 / (cfg.pos_p_z * cfg.pos_p_z)
        self._path = PathTracker(k_point=cfg.pos_p_xy, v_max=cfg.vel_max_xy_m_s,
                                 brake_acc_m_s2=cfg.brake_acc_xy_m_s2)
        self._dt_lo, self._dt_hi = 0.25 * dt_s, 10.0 * dt_s
        # Per-step factors that depend only on a time step, recomputed when it changes (the
        # steps are nearly always nominal): derivative low-pass alphas, the engage fade.
        self._alpha_dte = -1.0
        self._alpha_acc = self._alpha_rate = 0.0
        self._fade_dt = -1.0
        self._fade_k = 1.0
        self._yaw_sp = math.nan  # yaw of the cached (−sin, cos) pair
        self._yaw_c = (0.0, 1.0)
        self._engaged = False
        self._engage_pending = False
        self._engage_thrust = 0.0
        self._reset_state()

    def _reset_state(self) -> None:
        self._ivx = self._ivy = self._ivz = 0.0  # velocity integrators [m/s²]
        self._bump_z = 0.0  # engage transfer term [m/s²], fades out
        self._irx = self._iry = self._irz = 0.0  # rate integrators [rad/s²]
        self._t_prev: int | None = None
        self._v_prev = (0.0, 0.0, 0.0)
        self._acc_f = (0.0, 0.0, 0.0)  # low-passed measured acceleration
        self._w_prev = (0.0, 0.0, 0.0)
        self._wdot_f = (0.0, 0.0, 0.0)  # low-passed measured angular acceleration
        self._te_prev: int | None = None  # t_us of the last estimate differentiated

    # ------------------------------------------------------------------ engage
    def engage(self, t_us: int, est: StateEstimate, thrust_n: float) -> None:
        """Bumpless start: the first step reproduces ``thrust_n`` (within the integrator limit)."""
        self._reset_state()
        self._path.reset()
        self._t_prev = None
        self._v_prev = est.vel_ned_m_s
        self._w_prev = est.rate_frd_rad_s
        self._te_prev = est.t_us
        self._engaged = True
        self._engage_thrust = max(0.0, min(float(thrust_n), self.thrust_max_n)) if math.isfinite(thrust_n) else 0.0
        self._engage_pending = True

    # ------------------------------------------------------------------ step
    def step(self, t_us: int, est: StateEstimate, ref: FlatReference) -> ControlOutput:
        cfg = self.cfg
        if not self._engaged:
            self.engage(t_us, est, self._m * self._g)
        if type(ref) is not FlatReference:
            # A PathReference (what TFL flies): track its projected point (see pid_path).
            ref = self._path.flat(t_us, est.pos_ned_m, est.vel_ned_m_s, ref)
        # dt from the timestamps, clamped to a sane range around the nominal period
        tp = self._t_prev
        dt = self.dt_s if tp is None else (t_us - tp) * 1e-6
        if dt < self._dt_lo:
            dt = self._dt_lo
        elif dt > self._dt_hi:
            dt = self._dt_hi
        self._t_prev = t_us

        px, py, pz = est.pos_ned_m
        vx, vy, vz = est.vel_ned_m_s
        rpx, rpy, rpz = ref.pos_ned_m
        rvx, rvy, rvz = ref.vel_ned_m_s
        rax, ray, raz = ref.acc_ned_m_s2

        # ---- 1. position P → velocity setpoint (with feed-forward), limited
        kp, kpz = cfg.pos_p_xy, cfg.pos_p_z
        epx, epy, epz = rpx - px, rpy - py, rpz - pz
        en2 = epx * epx + epy * epy
        if en2 > self._sqrt_lin_xy2:
            en = math.sqrt(en2)
            s = math.sqrt(2.0 * cfg.brake_acc_xy_m_s2 * (en - 0.5 * self._sqrt_lin_xy)) / en
        else:
            s = kp
        vsx = s * epx + rvx
        vsy = s * epy + rvy
        if epz > self._sqrt_lin_z or epz < -self._sqrt_lin_z:
            ez_abs = abs(epz)
            s = math.sqrt(2.0 * cfg.brake_acc_z_m_s2 * (ez_abs - 0.5 * self._sqrt_lin_z)) / ez_abs
        else:
            s = kpz
        vsz = s * epz + rvz
        vmax = cfg.vel_max_xy_m_s
        n2 = vsx * vsx + vsy * vsy
        if n2 > vmax * vmax:
            s = vmax / math.sqrt(n2)
            vsx *= s
            vsy *= s
        if vsz < -cfg.vel_max_up_m_s:
            vsz = -cfg.vel_max_up_m_s
        elif vsz > cfg.vel_max_down_m_s:
            vsz = cfg.vel_max_down_m_s

        # ---- 2. velocity PID → acceleration setpoint
        # Derivatives on measurement, over the estimate's own time step: the estimator may run
        # slower than the controller, and a repeated estimate is no new information.
        te_prev = self._te_prev
        te = est.t_us
        fax, fay, faz = self._acc_f
        fresh = te_prev is None or te > te_prev
        if fresh:
            dte = dt if te_prev is None else (te - te_prev) * 1e-6
            self._te_prev = te
            lvx, lvy, lvz = self._v_prev
            self._v_prev = est.vel_ned_m_s
            if dte != self._alpha_dte:
                self._alpha_dte = dte
                self._alpha_acc = _lpf_alpha(cfg.acc_d_cutoff_hz, dte)
                self._alpha_rate = _lpf_alpha(cfg.rate_d_cutoff_hz, dte)
            a = self._alpha_acc
            inv_dte = 1.0 / dte
            fax += a * ((vx - lvx) * inv_dte - fax)
            fay += a * ((vy - lvy) * inv_dte - fay)
            faz += a * ((vz - lvz) * inv_dte - faz)
            self._acc_f = (fax, fay, faz)
        evx, evy, evz = vsx - vx, vsy - vy, vsz - vz
        kvp, kvpz = cfg.vel_p_xy, cfg.vel_p_z
        asx = kvp * evx + self._ivx - cfg.vel_d_xy * fax + rax
        asy = kvp * evy + self._ivy - cfg.vel_d_xy * fay + ray
        asz = kvpz * evz - cfg.vel_d_z * faz + raz
        no_fix = not est.position_valid
        if no_fix:
            # No position fix for the estimator's timeout: the dead-reckoned horizontal state
            # drifts, so hold level (PX4's fallback to altitude mode); z stays on the baro.
            asx = asy = 0.0
        m, g = self._m, self._g
        if self._engage_pending:
            # Bumpless: the first vertical force −T cos(tilt) = m (a_z − g) must be the
            # current one. The integrator takes the steady part (current thrust vs. weight,
            # as a thrust-model error would); the rest — what cancels the P term of a large
            # error at engage — goes into a term that fades out over engage_blend_s.
            self._engage_pending = False
            w, x, y, z = est.q_ned_frd
            c22 = 1.0 - 2.0 * (x * x + y * y)
            target = g - self._engage_thrust * max(c22, 0.1) / m
            lim = cfg.vel_i_max_z_m_s2
            iz = target - raz
            if abs(iz) > 0.3 * g:
                # Idle rotors on the ground (or a spool-up): the current thrust says nothing
                # about the model's error; leave the integrator empty.
                iz = 0.0
            self._ivz = lim if iz > lim else -lim if iz < -lim else iz
            self._bump_z = target - asz - self._ivz
        else:
            if dt != self._fade_dt:
                self._fade_dt = dt
                self._fade_k = math.exp(-dt / cfg.engage_blend_s)
            self._bump_z *= self._fade_k
        asz += self._ivz + self._bump_z

        # ---- 3. thrust vector with vertical priority, tilt and thrust limits
        fz = m * (asz - g)  # NED: negative is up
        tmax, tmin = self.thrust_max_n, self.thrust_min_n
        sat_z = 0
        if fz < -tmax:
            fz, sat_z = -tmax, -1  # wants more upward thrust than available
        elif fz > -tmin:
            fz, sat_z = -tmin, 1
        fx, fy = m * asx, m * asy
        fxy2 = fx * fx + fy * fy
        lim_xy = -fz * self._tan_tilt
        rem2 = tmax * tmax - fz * fz
        if rem2 < lim_xy * lim_xy:
            lim_xy = math.sqrt(rem2) if rem2 > 0.0 else 0.0
        sat_xy = fxy2 > lim_xy * lim_xy
        if sat_xy:
            s = lim_xy / math.sqrt(fxy2)
            fx *= s
            fy *= s
        # anti-windup: horizontal tracking ARW, vertical conditional integration
        if sat_xy:
            ex_aw = evx - self._arw_xy * (asx - fx / m)
            ey_aw = evy - self._arw_xy * (asy - fy / m)
        else:
            ex_aw, ey_aw = evx, evy
        emax = cfg.vel_i_err_max_m_s
        ex_aw = emax if ex_aw > emax else -emax if ex_aw < -emax else ex_aw
        ey_aw = emax if ey_aw > emax else -emax if ey_aw < -emax else ey_aw
        # Integrate only what pushes toward the position reference: while braking into a
        # setpoint the velocity error opposes the position error and is a transient, not a
        # disturbance (a steady disturbance gives both the same sign).
        if ex_aw * epx < 0.0:
            ex_aw = 0.0
        if ey_aw * epy < 0.0:
            ey_aw = 0.0
        band2 = cfg.vel_i_band_m * cfg.vel_i_band_m
        if en2 > band2 or no_fix:
            ex_aw = ey_aw = 0.0
        ki, lim = cfg.vel_i_xy * dt, cfg.vel_i_max_xy_m_s2
        ivx = self._ivx + ki * ex_aw
        ivy = self._ivy + ki * ey_aw
        self._ivx = lim if ivx > lim else -lim if ivx < -lim else ivx
        self._ivy = lim if ivy > lim else -lim if ivy < -lim else ivy
        if not ((sat_z < 0 and evz < 0.0) or (sat_z > 0 and evz > 0.0)):
            lim = cfg.vel_i_max_z_m_s2
            ez_i = emax if evz > emax else -emax if evz < -emax else evz
            if ez_i * epz < 0.0 or epz * epz > band2:
                ez_i = 0.0
            ivz = self._ivz + cfg.vel_i_z * dt * ez_i
            self._ivz = lim if ivz > lim else -lim if ivz < -lim else ivz
        thrust = math.sqrt(fx * fx + fy * fy + fz * fz)
        inv = 1.0 / thrust
        bzx, bzy, bzz = -fx * inv, -fy * inv, -fz * inv  # desired body z (down) in NED

        # ---- 4. attitude: desired attitude from body z and yaw, PX4 reduced-attitude P
        yaw_sp = ref.yaw_rad
        if yaw_sp != self._yaw_sp:
            self._yaw_sp = yaw_sp
            self._yaw_c = (-math.sin(yaw_sp), math.cos(yaw_sp))
        qd = _bodyz_yaw_to_quat(bzx, bzy, bzz, self._yaw_c)
        w, x, y, z = est.q_ned_frd
        # current body z in NED (third column of R)
        ezx = 2.0 * (x * z + w * y)
        ezy = 2.0 * (y * z - w * x)
        ezz = 1.0 - 2.0 * (x * x + y * y)
        # shortest rotation taking e_z to e_z,d (world frame)
        dot = ezx * bzx + ezy * bzy + ezz * bzz
        cx = ezy * bzz - ezz * bzy
        cy = ezz * bzx - ezx * bzz
        cz = ezx * bzy - ezy * bzx
        if dot > -0.999:
            rw = 1.0 + dot
            n = 1.0 / math.sqrt(rw * rw + cx * cx + cy * cy + cz * cz)
            rw, rx_, ry_, rz_ = rw * n, cx * n, cy * n, cz * n
            # reduced setpoint: q_red = q_rot ⊗ q
            qrw = rw * w - rx_ * x - ry_ * y - rz_ * z
            qrx = rw * x + rx_ * w + ry_ * z - rz_ * y
            qry = rw * y - rx_ * z + ry_ * w + rz_ * x
            qrz = rw * z + rx_ * y - ry_ * x + rz_ * w
            # q_mix = q_red⁻¹ ⊗ q_d : a rotation about body z
            dw, dx, dy, dz = qd
            mw = qrw * dw + qrx * dx + qry * dy + qrz * dz
            mz = qrw * dz - qrz * dw - qrx * dy + qry * dx
            if mw < 0.0:
                mw, mz = -mw, -mz
            mw = 1.0 if mw > 1.0 else mw
            mz = 1.0 if mz > 1.0 else -1.0 if mz < -1.0 else mz
            yw = self._yaw_w
            c = math.cos(yw * math.acos(mw))
            s = math.sin(yw * math.asin(mz))
            # q_d ← q_red ⊗ (c, 0, 0, s)
            dw = qrw * c - qrz * s
            dx = qrx * c + qry * s
            dy = qry * c - qrx * s
            dz = qrz * c + qrw * s
        else:
            dw, dx, dy, dz = qd  # ~180° away: PX4 falls back to the full attitude
        # attitude error in body: q_e = q⁻¹ ⊗ q_d, e = 2 sign(w) vec
        ew = w * dw + x * dx + y * dy + z * dz
        ex = w * dx - x * dw - y * dz + z * dy
        ey = w * dy + x * dz - y * dw - z * dx
        ez = w * dz - x * dy + y * dx - z * dw
        k2 = 2.0 if ew >= 0.0 else -2.0
        pr, pp, pyw = self._att_p
        wsx = pr * k2 * ex
        wsy = pp * k2 * ey
        wsz = pyw * k2 * ez
        # yaw-rate feed-forward: world z rate seen in the body (third row of R)
        yr = ref.yaw_rate_rad_s
        if yr != 0.0:
            wsx += 2.0 * (x * z - w * y) * yr
            wsy += 2.0 * (y * z + w * x) * yr
            wsz += (1.0 - 2.0 * (x * x + y * y)) * yr
        rmax, ymax = cfg.rate_max_rp_rad_s, cfg.rate_max_yaw_rad_s
        wsx = rmax if wsx > rmax else -rmax if wsx < -rmax else wsx
        wsy = rmax if wsy > rmax else -rmax if wsy < -rmax else wsy
        wsz = ymax if wsz > ymax else -ymax if wsz < -ymax else wsz

        # ---- 5. rate PID → angular acceleration → torque
        ox, oy, oz = est.rate_frd_rad_s
        dwx, dwy, dwz = self._wdot_f
        if fresh:
            lwx, lwy, lwz = self._w_prev
            self._w_prev = est.rate_frd_rad_s
            a = self._alpha_rate
            dwx += a * ((ox - lwx) * inv_dte - dwx)
            dwy += a * ((oy - lwy) * inv_dte - dwy)
            dwz += a * ((oz - lwz) * inv_dte - dwz)
            self._wdot_f = (dwx, dwy, dwz)
        erx, ery, erz = wsx - ox, wsy - oy, wsz - oz
        krp, kry = cfg.rate_p_rp, cfg.rate_p_yaw
        alx = krp * erx + self._irx - cfg.rate_d_rp * dwx
        aly = krp * ery + self._iry - cfg.rate_d_rp * dwy
        alz = kry * erz + self._irz - cfg.rate_d_yaw * dwz + ref.yaw_acc_rad_s2
        lim = cfg.rate_i_max_rp_rad_s2
        k = cfg.rate_i_rp * dt
        irx = self._irx + k * erx
        iry = self._iry + k * ery
        self._irx = lim if irx > lim else -lim if irx < -lim else irx
        self._iry = lim if iry > lim else -lim if iry < -lim else iry
        lim = cfg.rate_i_max_yaw_rad_s2
        irz = self._irz + cfg.rate_i_yaw * dt * erz
        self._irz = lim if irz > lim else -lim if irz < -lim else irz
        # τ = I α + ω × I ω
        i00, i01, i02 = self._i00, self._i01, self._i02
        i10, i11, i12 = self._i10, self._i11, self._i12
        i20, i21, i22 = self._i20, self._i21, self._i22
        hx = i00 * ox + i01 * oy + i02 * oz
        hy = i10 * ox + i11 * oy + i12 * oz
        hz = i20 * ox + i21 * oy + i22 * oz
        tqx = i00 * alx + i01 * aly + i02 * alz + (oy * hz - oz * hy)
        tqy = i10 * alx + i11 * aly + i12 * alz + (oz * hx - ox * hz)
        tqz = i20 * alx + i21 * aly + i22 * alz + (ox * hy - oy * hx)

        wrench = WrenchCommand(thrust_n=thrust, torque_frd_n_m=(tqx, tqy, tqz))
        signals = (("vel_sp_n_m_s", vsx), ("vel_sp_e_m_s", vsy), ("vel_sp_d_m_s", vsz),
                   ("acc_sp_n_m_s2", fx / m), ("acc_sp_e_m_s2", fy / m),
                   ("tilt_sp_rad", math.acos(bzz if bzz < 1.0 else 1.0)))
        if no_fix:
            return ControlOutput(wrench=wrench, status=ControlStatus.DEGRADED,
                                 reason="no position fix: holding level, altitude on the baro",
                                 target=ref, signals=signals)
        if sat_z or sat_xy:
            reason = "thrust limit" if sat_z else "tilt/thrust limit on horizontal acceleration"
            return ControlOutput(wrench=wrench, status=ControlStatus.SATURATED, reason=reason,
                                 target=ref, signals=signals)
        return ControlOutput(wrench=wrench, target=ref, signals=signals)

    # ------------------------------------------------------------------ introspection
    @property
    def velocity_integrator_m_s2(self) -> tuple[float, float, float]:
        return (self._ivx, self._ivy, self._ivz)

    @property
    def rate_integrator_rad_s2(self) -> tuple[float, float, float]:
        return (self._irx, self._iry, self._irz)


def _roll_pitch_authority(model: VehicleModel) -> float:
    """The smaller of the roll and pitch angular accelerations reachable at hover thrust."""
    alloc = Allocator(model)
    best = math.inf
    for axis in (0, 1):
        big = [0.0, 0.0, 0.0]
        big[axis] = 1e6
        w = alloc.wrench_from_thrusts(alloc.allocate(WrenchCommand(thrust_n=model.weight_n,
                                                                   torque_frd_n_m=(big[0], big[1], big[2]))))
        best = min(best, abs(w.torque_frd_n_m[axis]) / model.inertia_kg_m2[axis][axis])
    return best


def _bodyz_yaw_to_quat(bzx: float, bzy: float, bzz: float,
                       yaw_y: tuple[float, float]) -> tuple[float, float, float, float]:
    """Attitude whose body z is ``bz`` (unit, NED) and whose heading is ``yaw`` (PX4 bodyzToAttitude).

    ``yaw_y`` is ``(−sin yaw, cos yaw)``: the yaw direction's y axis, which the body y is
    kept closest to (in the plane orthogonal to bz).
    """
    ycx, ycy = yaw_y
    # body x = y_C × body_z
    bxx = ycy * bzz
    bxy = -ycx * bzz
    bxz = ycx * bzy - ycy * bzx
    if bzz < 0.0:  # upside down: keep the heading meaningful
        bxx, bxy, bxz = -bxx, -bxy, -bxz
    n2 = bxx * bxx + bxy * bxy + bxz * bxz
    if n2 < 1e-12:  # body z horizontal: any x orthogonal to it
        bxx, bxy, bxz = 0.0, 0.0, 1.0
    else:
        n = 1.0 / math.sqrt(n2)
        bxx, bxy, bxz = bxx * n, bxy * n, bxz * n
    # body y = body z × body x
    byx = bzy * bxz - bzz * bxy
    byy = bzz * bxx - bzx * bxz
    byz = bzx * bxy - bzy * bxx
    # R columns (bx, by, bz) → quaternion (Shepperd)
    r00, r11, r22 = bxx, byy, bzz
    tr = r00 + r11 + r22
    if tr > 0.0:
        s = 0.5 / math.sqrt(tr + 1.0)
        return (0.25 / s, (byz - bzy) * s, (bzx - bxz) * s, (bxy - byx) * s)
    if r00 > r11 and r00 > r22:
        s = 2.0 * math.sqrt(1.0 + r00 - r11 - r22)
        return ((byz - bzy) / s, 0.25 * s, (byx + bxy) / s, (bzx + bxz) / s)
    if r11 > r22:
        s = 2.0 * math.sqrt(1.0 + r11 - r00 - r22)
        return ((bzx - bxz) / s, (byx + bxy) / s, 0.25 * s, (bzy + byz) / s)
    s = 2.0 * math.sqrt(1.0 + r22 - r00 - r11)
    return ((bxy - byx) / s, (bzx + bxz) / s, (bzy + byz) / s, 0.25 * s)
