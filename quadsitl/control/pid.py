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

The arithmetic of ``step`` is ``pid_kernel.pid_step``: plain floats, one kernel, compiled at
construction (``quadsitl.kernels``; ``QUADSITL_JIT=0`` flies the Python reference).
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping
from typing import Any

import numpy as np

from mission.flat_reference import FlatReference
from qsconfig import from_mapping
from quadsitl.control import pid_kernel as K
from quadsitl.control.allocation import Allocator
from quadsitl.control.base import ControlOutput, ControlStatus, WrenchCommand
from quadsitl.control.model import VehicleModel
from quadsitl.control.pid_config import PidConfig
from quadsitl.control.pid_path import PathTracker, flat_reference
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.kernels import callable_from_kernels, compiled, jit_enabled

__all__ = ["PidConfig", "PidController", "make"]


def make(model: VehicleModel, cfg: Mapping[str, object], dt_s: float) -> PidController:
    """Build the baseline from the scenario's ``controller_profile:`` mapping (may be empty)."""
    return PidController(model, from_mapping(PidConfig, cfg, "controller_profile"), dt_s)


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
        tilt = model.max_tilt_rad if cfg.tilt_max_deg is None else math.radians(cfg.tilt_max_deg)
        self.tilt_max_rad = tilt
        self.thrust_min_n = cfg.thrust_min_frac * model.max_total_thrust_n
        self.thrust_max_n = cfg.thrust_max_frac * model.max_total_thrust_n
        kp_rp = 0.5 * (cfg.att_p_roll + cfg.att_p_pitch)
        sqrt_lin_xy = cfg.brake_acc_xy_m_s2 / (cfg.pos_p_xy * cfg.pos_p_xy)
        self._path = PathTracker(k_point=cfg.pos_p_xy, v_max=cfg.vel_max_xy_m_s,
                                 brake_acc_m_s2=cfg.brake_acc_xy_m_s2)
        (i00, i01, i02), (i10, i11, i12), (i20, i21, i22) = model.inertia_kg_m2
        params = [0.0] * K.N_PARAM
        for index, value in (
            (K.KP_XY, cfg.pos_p_xy), (K.KP_Z, cfg.pos_p_z), (K.BRAKE_XY, cfg.brake_acc_xy_m_s2),
            # square-root controller: linear below e_lin = a / k², where both branches meet
            # in value and slope
            (K.SQRT_LIN_XY, sqrt_lin_xy), (K.SQRT_LIN_XY2, sqrt_lin_xy * sqrt_lin_xy),
            (K.BRAKE_Z, cfg.brake_acc_z_m_s2), (K.SQRT_LIN_Z, cfg.brake_acc_z_m_s2 / (cfg.pos_p_z * cfg.pos_p_z)),
            (K.VMAX_XY, cfg.vel_max_xy_m_s), (K.VMAX_UP, cfg.vel_max_up_m_s), (K.VMAX_DOWN, cfg.vel_max_down_m_s),
            (K.ACC_D_HZ, cfg.acc_d_cutoff_hz), (K.RATE_D_HZ, cfg.rate_d_cutoff_hz),
            (K.KV_XY, cfg.vel_p_xy), (K.KV_Z, cfg.vel_p_z), (K.KD_XY, cfg.vel_d_xy), (K.KD_Z, cfg.vel_d_z),
            (K.MASS, model.mass_kg), (K.G, model.gravity_m_s2), (K.IMAX_Z, cfg.vel_i_max_z_m_s2),
            (K.BLEND_S, cfg.engage_blend_s), (K.TMAX, self.thrust_max_n), (K.TMIN, self.thrust_min_n),
            (K.TAN_TILT, math.tan(tilt)), (K.ARW_XY, 2.0 / cfg.vel_p_xy), (K.EMAX, cfg.vel_i_err_max_m_s),
            (K.BAND, cfg.vel_i_band_m), (K.KI_XY, cfg.vel_i_xy), (K.IMAX_XY, cfg.vel_i_max_xy_m_s2),
            (K.KI_Z, cfg.vel_i_z), (K.ATT_R, cfg.att_p_roll), (K.ATT_P, cfg.att_p_pitch), (K.ATT_Y, kp_rp),
            (K.YAW_W, min(1.0, max(0.0, cfg.att_p_yaw / kp_rp))),
            (K.RMAX_RP, cfg.rate_max_rp_rad_s), (K.RMAX_YAW, cfg.rate_max_yaw_rad_s),
            (K.KR_RP, cfg.rate_p_rp), (K.KR_YAW, cfg.rate_p_yaw), (K.KRD_RP, cfg.rate_d_rp),
            (K.KRD_YAW, cfg.rate_d_yaw), (K.RIMAX_RP, cfg.rate_i_max_rp_rad_s2), (K.KRI_RP, cfg.rate_i_rp),
            (K.RIMAX_YAW, cfg.rate_i_max_yaw_rad_s2), (K.KRI_YAW, cfg.rate_i_yaw),
            (K.I00, i00), (K.I01, i01), (K.I02, i02), (K.I10, i10), (K.I11, i11), (K.I12, i12),
            (K.I20, i20), (K.I21, i21), (K.I22, i22),
            (K.DT, dt_s), (K.DT_LO, 0.25 * dt_s), (K.DT_HI, 10.0 * dt_s),
        ):
            params[index] = float(value)
        state = [0.0] * K.N_STATE
        # Per-step factors that depend only on a time step, recomputed when it changes (the
        # steps are nearly always nominal): derivative low-pass alphas, the engage fade; and
        # the yaw of the cached (−sin, cos) pair.
        state[K.ALPHA_DTE] = state[K.FADE_DT] = -1.0
        state[K.FADE_K] = 1.0
        state[K.YAW_SP] = math.nan
        state[K.YAW_CY] = 1.0
        self._engaged = False
        self._s: Any
        self._p: Any
        if jit_enabled():
            # Arrays for the compiled kernel, warmed (compiled or loaded from the cache) now
            # on a copy of the state, flying level at the hover thrust.
            self._s, self._p = np.array(state), np.array(params)
            callable_from_kernels(K.derivative_lowpass)  # the kernel's shared helper
            warm = self._s.copy()
            warm[K.ENGAGE_PENDING], warm[K.ENGAGE_THRUST] = 1.0, self._m * self._g
            self._kernel = compiled(K.pid_step, warm, self._p, 0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                                    1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0, True, 0.0, 0.0, 0.0,
                                    0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, one_signature=True)
        else:
            self._s, self._p = state, params  # lists: faster to index from Python
            self._kernel = K.pid_step
        self._reset_state()

    def _reset_state(self) -> None:
        s = self._s
        # velocity [m/s²] and rate [rad/s²] integrators, the engage transfer term (fades
        # out), the filters and their last samples
        for i in (K.IVX, K.IVY, K.IVZ, K.BUMP_Z, K.IRX, K.IRY, K.IRZ, K.VPX, K.VPY, K.VPZ, K.AFX, K.AFY,
                  K.AFZ, K.WPX, K.WPY, K.WPZ, K.DWX, K.DWY, K.DWZ, K.ENGAGE_PENDING):
            s[i] = 0.0
        s[K.T_PREV] = s[K.TE_PREV] = math.nan  # no previous step, no estimate differentiated

    # ------------------------------------------------------------------ engage
    def engage(self, t_us: int, est: StateEstimate, thrust_n: float) -> None:
        """Bumpless start: the first step reproduces ``thrust_n`` (within the integrator limit)."""
        self._reset_state()
        self._path.reset()
        s = self._s
        s[K.VPX], s[K.VPY], s[K.VPZ] = est.vel_ned_m_s
        s[K.WPX], s[K.WPY], s[K.WPZ] = est.rate_frd_rad_s
        s[K.TE_PREV] = est.t_us
        self._engaged = True
        s[K.ENGAGE_THRUST] = max(0.0, min(float(thrust_n), self.thrust_max_n)) if math.isfinite(thrust_n) else 0.0
        s[K.ENGAGE_PENDING] = 1.0

    # ------------------------------------------------------------------ step
    def step(self, t_us: int, est: StateEstimate, ref: FlatReference) -> ControlOutput:
        self.step_wrench(t_us, est, ref)
        return self.last_output()

    def step_wrench(self, t_us: int, est: StateEstimate, ref: FlatReference) -> tuple[float, float, float, float]:
        """:meth:`step` without building its message: ``(thrust, τx, τy, τz)`` as floats (the
        flight stack's per-tick path); :meth:`last_output` builds the message when read."""
        if not self._engaged:
            self.engage(t_us, est, self._m * self._g)
        target: FlatReference | tuple
        if type(ref) is FlatReference:
            rpx, rpy, rpz = ref.pos_ned_m
            rvx, rvy, rvz = ref.vel_ned_m_s
            rax, ray, raz = ref.acc_ned_m_s2
            yaw, yaw_rate, yaw_acc = ref.yaw_rad, ref.yaw_rate_rad_s, ref.yaw_acc_rad_s2
            target = ref
        else:
            # A PathReference (what TFL flies): track its projected point (see pid_path), as
            # floats; the FlatReference is built when read (``last_output``).
            target = self._path.flat_floats(t_us, est.pos_ned_m, est.vel_ned_m_s, ref)
            rpx, rpy, rpz, rvx, rvy, rvz, rax, ray, raz, yaw, yaw_rate = target
            yaw_acc = 0.0
        px, py, pz = est.pos_ned_m
        vx, vy, vz = est.vel_ned_m_s
        w, x, y, z = est.q_ned_frd
        ox, oy, oz = est.rate_frd_rad_s
        out = self._kernel(self._s, self._p, t_us, px, py, pz, vx, vy, vz, w, x, y, z, ox, oy, oz,
                           est.t_us, est.position_valid, rpx, rpy, rpz, rvx, rvy, rvz, rax, ray, raz,
                           yaw, yaw_rate, yaw_acc)
        self._last = (out, target)
        return out[0], out[1], out[2], out[3]

    def last_output(self) -> ControlOutput:
        """The last step's wrench, status, target and logged signals, as a message."""
        (thrust, tqx, tqy, tqz, vsx, vsy, vsz, acx, acy, tilt, status), target = self._last
        ref = flat_reference(target) if isinstance(target, tuple) else target
        wrench = WrenchCommand(thrust_n=thrust, torque_frd_n_m=(tqx, tqy, tqz))
        signals = (("vel_sp_n_m_s", vsx), ("vel_sp_e_m_s", vsy), ("vel_sp_d_m_s", vsz),
                   ("acc_sp_n_m_s2", acx), ("acc_sp_e_m_s2", acy), ("tilt_sp_rad", tilt))
        if status == K.OK:
            return ControlOutput(wrench=wrench, target=ref, signals=signals)
        if status == K.NO_FIX:
            return ControlOutput(wrench=wrench, status=ControlStatus.DEGRADED,
                                 reason="no position fix: holding level, altitude on the baro",
                                 target=ref, signals=signals)
        reason = "thrust limit" if status == K.THRUST_LIMIT else "tilt/thrust limit on horizontal acceleration"
        return ControlOutput(wrench=wrench, status=ControlStatus.SATURATED, reason=reason,
                             target=ref, signals=signals)

    # ------------------------------------------------------------------ introspection
    @property
    def velocity_integrator_m_s2(self) -> tuple[float, float, float]:
        s = self._s
        return (float(s[K.IVX]), float(s[K.IVY]), float(s[K.IVZ]))

    @property
    def rate_integrator_rad_s2(self) -> tuple[float, float, float]:
        s = self._s
        return (float(s[K.IRX]), float(s[K.IRY]), float(s[K.IRZ]))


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

