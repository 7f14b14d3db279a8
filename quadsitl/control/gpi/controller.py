"""The GPI trajectory-tracking controller (Fernández-Caballero et al. 2015), one step per tick.

Signal flow (frame P = NWU/FLU inside, see ``frames.py``; NED/FRD at the edges):

1. Feedback, as the sensors deliver it — no derivative observer:
   - position: ``est.pos_meas_ned_m`` (the latest raw fix) → errors e_x, e_y, e_z of eq. 51
     (the fused ``est.pos_ned_m`` while the fix is stale, ``stale_fix_s``);
     the reference is taken at the fix's timestamp ``est.pos_meas_t_us`` (Taylor shift with
     the reference's own derivatives), so feedback and reference describe the same instant;
   - yaw: ``est.heading_meas_rad`` → e_ψ of the yaw block (Fig. 2);
   - attitude (``est.q_ned_frd`` → φ, θ, ψ) and body rates (``est.rate_frd_rad_s`` → φ̇, θ̇, ψ̇ by
     the Euler-rate kinematics) → N and B of eq. 34 (``flatness.py``), and the rate loop;
   - u, u̇ are the controller's own states (the second-order dynamic extension, eq. 15/16).
   With ``derivatives: estimated`` (the ``gps`` preset, not the paper's) x, y, z instead take
   e, ė from the estimator's fused position and velocity and ë, e⃛ from the model
   (``_injected_snap``, design.Derivatives), and from the ground start at lift-off.
2. Compensators (eq. 51, discretised pole-matched in δ form, optionally with roll-off poles,
   ``design.py``; the bank and its anti-windup: ``compensators.py``): Υ = y*⁽⁴⁾ − C(s) e per axis; τψ = ψ̈* − C_ψ(s) e_ψ. The feed-forward
   y*⁽⁴⁾, ψ̈* is the reference at the control instant.
3. Input transformation (eq. 35, yaw-aware): (ü, τθ, τφ) = N⁻¹(Υ − B).
   With ``drag_ned_n_s_m`` the feed-forward also carries the linear drag: y*⁽⁴⁾ + (D/m) y*⃛.
4. Limits: τθ, τφ braked by a tilt barrier (the Euler angle cannot pass the tilt limit); u kept
   in [u_min, u_max] (u̇ zeroed at the stop). While a limit acts, the compensator states are
   corrected by the input the limits let through (observer-form anti-windup, ``AntiWindup``
   in config.py; ``freeze`` is the old conditional integration) and the status says SATURATED.
5. Dynamic extension: u, u̇ integrated exactly over the period (ü held); the thrust sent is
   the mean of u over the coming period, led by the model's rotor time constant τ_m:
   u + τ_m u̇ inverts a first-order motor lag exactly, with u̇ a state (no differentiation).
6. Rotational realisation, body FRD: ω̇* = W(φ, θ) η̈* + Ẇ η̇ (η̈* = commanded Euler accelerations),
   then an inner body-rate loop following ω_ref = ∫ω̇*: τ = J (ω̇* + k_ω (ω_ref − ω)) + ω × Jω.
   With k_ω = 0 this is the paper's plain "torques are angular accelerations" through J.
   ω_ref stays within ``rate_ref_band_rad_s`` of ω (no wind-up where the body cannot turn).
   Optionally (``torque_lag_lead``, off) the torque is led by its command's difference.
7. WrenchCommand(thrust, torque) → the shared allocation (``quadsitl.control.allocation``).

Fix scheduling (``fix_schedule``): with a profile that names no preset, the ``gps`` preset
is flown until the fixes prove motion-capture fast; hand-overs keep y* + δ (``_take_over``).

Guards: u below u_min and |φ|, |θ| beyond ``singular_guard_rad`` use floors in N⁻¹ and W⁻¹
(status DEGRADED, reason says which). Engagement is bumpless: u = the thrust being commanded,
u̇ = 0, ω_ref = ω, the reference governor (below) anchored on the vehicle so the error is
zero, and the compensator states zero (their steady state for zero error). Engaged below
half the weight (on the ground, rotors idle), it first spools the thrust up to 0.95·m·g
along a smoothstep (rates damped, no position feedback), waits while the reference rests on
the ground, and engages the GPI when it moves — N is singular at u = 0. Engaged at low
thrust more than ``ground_clearance_m`` above home (a scenario starting in the air), it
starts from u = m·g.

Reference governor (not in the paper, ``governor.py``): the GPI tracks y* + δ, δ anchored on
the vehicle (position from the fix, velocity from the estimator, acceleration and jerk from
the model with u, u̇, attitude and rates) at engagement, beyond ``reanchor_error_m`` and at
steps in y*, and decaying along C⁴ responses (at a rate chosen per anchor within the limits,
``governor_max_rad_s``). Stale-fix fallback (``stale_fix_s``): while the raw fix is stale the
feedback takes the fused position; the change of source shifts δ (``_switch_source``).
"""

from __future__ import annotations

import math

from firmware_sim.rotations import quat_rotate, quat_to_euler, wrap_pi
from mission.flat_reference import FlatReference
from quadsitl.control.base import ControlOutput, ControlStatus, WrenchCommand
from quadsitl.control.gpi.compensators import CompensatorBank
from quadsitl.control.gpi.config import AntiWindup, GpiConfig, PositionFeedback, drag_ned_feedforward, inner_capped
from quadsitl.control.gpi.flatness import body_acc_from_euler, body_torque, euler_rates, invert, n_and_b
from quadsitl.control.gpi.frames import euler_ned_to_p, euler_p_to_ned, vec_ned_to_p, yaw_ned_to_p
from quadsitl.control.gpi.governor import ReferenceGovernor, adaptive_rate
from quadsitl.control.model import VehicleModel
from quadsitl.estimation.estimate import StateEstimate

_MAX_FIX_AGE_S = 0.2


class GpiController:
    name = "gpi"

    def __init__(self, model: VehicleModel, cfg: GpiConfig, dt_s: float, path: str = "controller_profile",
                 slow_fix: GpiController | None = None) -> None:
        self.model = model
        # flown instead while the position fixes are slow (see _fix_scheduled_step)
        self.slow_fix = slow_fix
        self.fast_fix_us = round(cfg.fast_fix_interval_s * 1e6)
        self.cfg = cfg
        self.dt = dt_s
        taus = [max(r.time_constant_s, r.tau_down_s) if cfg.motor_lag_slow_side else r.time_constant_s for r in model.rotors]
        self.bank = CompensatorBank(inner_capped(cfg, max(max(r.time_constant_s, r.tau_down_s) for r in model.rotors)), dt_s, path)
        self.injected = self.bank.injected
        self.aw = cfg.anti_windup
        self.mass = model.mass_kg
        self.g = model.gravity_m_s2
        self.weight = model.weight_n
        self.inertia = model.inertia_kg_m2
        self.u_min = cfg.thrust_min_frac_weight * self.weight
        self.u_max = cfg.thrust_max_frac * model.max_total_thrust_n
        self.max_tilt = cfg.max_tilt_rad if cfg.max_tilt_rad is not None else model.max_tilt_rad
        self.cguard = math.cos(cfg.singular_guard_rad)
        wb = cfg.tilt_barrier_rad_s
        self.kb1, self.kb2 = wb * wb, 2.0 * wb
        self.k_rate = cfg.rate_loop_rad_s
        self.rate_band = cfg.rate_ref_band_rad_s
        self.reanchor = cfg.reanchor_error_m
        self.holdoff_us = round(cfg.reanchor_holdoff_s * 1e6)
        self._t_anchor_us = -(10**15)
        # the rotors' lag the thrust is led by: spin-up, or the slower side (GpiConfig.motor_lag_slow_side)
        self.tau_motor = sum(taus) / len(taus) if cfg.motor_lag_lead else 0.0
        hz = cfg.anchor_acc_hz
        self.acc_alpha = None if hz is None else 1.0 - math.exp(-2.0 * math.pi * hz * dt_s)
        self._vel_prev: tuple[float, float, float] | None = None  # _track_acc's, kept across engagements
        self._acc_est: list[float] | None = None
        self.filtered = cfg.position_feedback is PositionFeedback.FILTERED
        self.stale_us = None if cfg.stale_fix_s is None else round(cfg.stale_fix_s * 1e6)
        drag = cfg.drag_ned_n_s_m if cfg.drag_ned_n_s_m is not None else drag_ned_feedforward(model)
        self.drag_per_kg = tuple(d / model.mass_kg for d in drag)
        # two chains per axis: (position, velocity) back at ω_s, (acceleration, jerk) out at ω_f
        ws = cfg.governor_rad_s
        wf = cfg.governor_fast_rad_s if cfg.governor_fast_rad_s is not None else ws
        self.governor = ReferenceGovernor(ws, wf, dt_s, cfg.jump_vel_m_s if cfg.jump_anchor else None, cfg.jump_acc_m_s2,
                                          cfg.jump_pos_m, adaptive_rate(cfg, model, self.max_tilt))
        self._reset(0.0)
        self._fix_t_us: int | None = None
        self._fix_gaps_us: list[int] = []
        self._on_slow = slow_fix is not None
        self._last_thrust = 0.0

    # ------------------------------------------------------------------ state
    def _reset(self, thrust_n: float) -> None:
        self.u = thrust_n
        self.du = 0.0
        self.bank.reset()
        self._on_fused = self.filtered  # the feedback's source, and its last error (None: none yet)
        self._e_meas: tuple[float, float, float] | None = None
        self.w_ref = [0.0, 0.0, 0.0]
        self.spool: tuple[float, float, int] | None = None  # (from N, duration s, start µs)
        self._pending_bumpless = False
        self._from_ground = False
        self._last_torque: tuple[float, float, float] | None = None
        # derivatives: estimated, engaged from the ground: the height (NED z) to climb past
        # before the x, y feedback acts (see GpiConfig.lift_off_m); None: not holding
        self._ground_hold_z: float | None = None
        # per NED axis (δ, δ̇, δ̈, δ⃛) of the slow chain, then of the fast one; None: inactive
        self.governor.reset()

    def engage(self, t_us: int, est: StateEstimate, thrust_n: float) -> None:
        self._fix_t_us = None
        self._fix_gaps_us = []
        self._on_slow = self.slow_fix is not None  # until the fixes prove fast: the safe side
        self._last_thrust = max(thrust_n, 0.0)
        if self.slow_fix is not None:
            self.slow_fix.engage(t_us, est, thrust_n)
        self._engage_own(t_us, est, thrust_n)

    def _take_over(self, other: GpiController) -> None:
        """Continue from ``other``'s thrust states, spool-up and governed reference (the same
        y* + δ, so the hand-over moves nothing), with this profile's compensators at rest.
        Re-anchoring instead would take the estimator's velocity at that instant, which
        right after a start is not yet converged."""
        self._reset(other.u)
        self.du, self.w_ref, self.spool = other.du, list(other.w_ref), other.spool
        self._from_ground, self._last_torque = other._from_ground, other._last_torque
        self._ground_hold_z = other._ground_hold_z if self.injected is not None else None
        self._pending_bumpless = other._pending_bumpless
        self.governor.take_over(other.governor)
        self._t_anchor_us = other._t_anchor_us

    def _engage_own(self, t_us: int, est: StateEstimate, thrust_n: float) -> None:
        self._reset(max(thrust_n, 0.0))
        self.w_ref = list(est.rate_frd_rad_s)
        if thrust_n >= 0.5 * self.weight:
            self.u = min(max(thrust_n, self.u_min), self.u_max)
            self._pending_bumpless = True
        elif est.pos_ned_m[2] > -self.cfg.ground_clearance_m:
            # on (or at) the ground with idle rotors: spool up first (N is singular at u = 0)
            self.spool = (max(thrust_n, 0.0), self.cfg.spool_up_s, t_us)
        else:
            # airborne with no thrust history (a scenario starting in the air): there is no
            # command to be bumpless with, so start from the hover thrust
            self.u = self.weight
            self._pending_bumpless = True

    # ------------------------------------------------------------------ step
    def step(self, t_us: int, est: StateEstimate, ref: object) -> ControlOutput:
        assert isinstance(ref, FlatReference)
        slow = self.slow_fix
        if slow is not None:
            out = self._fix_scheduled_step(slow, t_us, est, ref)
            self._last_thrust = out.wrench.thrust_n
            return out
        return self._own_step(t_us, est, ref)

    def _fix_scheduled_step(self, slow: GpiController, t_us: int, est: StateEstimate, ref: FlatReference) -> ControlOutput:
        """Fix scheduling (``GpiConfig.fix_schedule``): fly ``slow`` (the ``gps`` preset) until
        the position fixes come at least every ``fast_fix_interval_s`` (the shortest of the
        last four gaps, so a dropout does not count), then this profile; a change of side
        engages the other one bumplessly at the thrust being commanded."""
        t_fix = est.pos_meas_t_us
        if t_fix != self._fix_t_us:
            if self._fix_t_us is not None:
                self._fix_gaps_us = (self._fix_gaps_us + [t_fix - self._fix_t_us])[-4:]
            self._fix_t_us = t_fix
        gaps = self._fix_gaps_us
        want_slow = len(gaps) < 3 or min(gaps) > self.fast_fix_us
        if want_slow != self._on_slow:
            if want_slow:
                slow._take_over(self)
            else:
                self._take_over(slow)
            self._on_slow = want_slow
        return slow._own_step(t_us, est, ref) if want_slow else self._own_step(t_us, est, ref)

    def _own_step(self, t_us: int, est: StateEstimate, ref: FlatReference) -> ControlOutput:
        if self.spool is not None:
            return self._spool_step(t_us, est, ref)
        return self._gpi_step(t_us, est, ref)

    def _spool_step(self, t_us: int, est: StateEstimate, ref: FlatReference) -> ControlOutput:
        """On the ground: thrust up to ``spool_frac_weight``·m·g along a smoothstep, then wait
        there (the ground carries the rest) until the reference leaves its resting point;
        the GPI engages bumplessly at that instant. Engaging while the ground still holds
        the vehicle would let the compensators integrate against a constraint they do not
        know about (a saturation), and kick at lift-off."""
        u0, dur, t0 = self.spool  # type: ignore[misc]
        tau = (t_us - t0) * 1e-6 / dur
        target = self.cfg.spool_frac_weight * self.weight
        if tau >= 1.0:
            resting = (
                ref.pos_ned_m[2] > -self.cfg.ground_clearance_m
                and max(map(abs, ref.vel_ned_m_s + ref.acc_ned_m_s2 + ref.jerk_ned_m_s3 + ref.snap_ned_m_s4)) < 1e-9
            )
            if not resting:
                self.spool = None
                self.u, self.du = target, 0.0
                self._pending_bumpless = True
                self._from_ground = True
                if self.injected is not None and self.cfg.lift_off_m is not None:
                    self._ground_hold_z = est.pos_ned_m[2] - self.cfg.lift_off_m
                return self._gpi_step(t_us, est, ref)
            tau = 1.0
        s = tau * tau * (3.0 - 2.0 * tau)
        thrust = u0 + (target - u0) * s
        p, q, r = est.rate_frd_rad_s
        k = self.k_rate if self.k_rate > 0.0 else 20.0
        tq = body_torque(self.inertia, (-k * p, -k * q, -k * r), (p, q, r))
        self.u = thrust
        return ControlOutput(
            wrench=WrenchCommand(thrust_n=thrust, torque_frd_n_m=tq),
            status=ControlStatus.DEGRADED,
            reason="gpi: on the ground, thrust spooled towards m·g, waiting for the reference to move (N is singular at u = 0)",
            target=ref,
            signals=(("u_thrust_n", thrust), ("u_dot", 0.0), ("spool", tau)),
        )

    def _gpi_step(self, t_us: int, est: StateEstimate, ref: FlatReference) -> ControlOutput:
        dt = self.dt
        if self.acc_alpha is not None:
            self._track_acc(est.vel_ned_m_s)
        # --- feedback (NED/FRD → P) ------------------------------------------------
        roll, pitch_n, yaw_n = quat_to_euler(est.q_ned_frd)
        p_r, q_r, r_r = est.rate_frd_rad_s
        droll, dpitch_n, dyaw_n, g_pitch = euler_rates(roll, pitch_n, p_r, q_r, r_r, self.cguard)
        ph, th, psi = euler_ned_to_p(roll, pitch_n, yaw_n)
        dph, dth, dpsi = euler_ned_to_p(droll, dpitch_n, dyaw_n)
        # reference at the fix's timestamp (feedback) and at t (feed-forward)
        fused = self.filtered or (self.stale_us is not None and t_us - est.pos_meas_t_us > self.stale_us)
        if fused:  # the estimator's fused position, valid at its t_us
            pm, t_meas = est.pos_ned_m, est.t_us
        else:  # the paper's way: the latest raw fix, as the sensor delivered it
            pm, t_meas = est.pos_meas_ned_m, est.pos_meas_t_us
        lag = self._lag(t_us, t_meas)
        pr, vr, ar, jr, sr = ref.pos_ned_m, ref.vel_ned_m_s, ref.acc_ned_m_s2, ref.jerk_ned_m_s3, ref.snap_ned_m_s4
        # the measured error against the plain reference, for a bumpless change of source
        e_meas = (pm[0] - (pr[0] - lag * vr[0]), pm[1] - (pr[1] - lag * vr[1]), pm[2] - (pr[2] - lag * vr[2]))
        if fused != self._on_fused:
            self._on_fused = fused
            if not self._pending_bumpless and self._e_meas is not None:
                self._switch_source(e_meas, self._e_meas)
        self._e_meas = e_meas
        if self._pending_bumpless:
            self._anchor(est, ref, lag, self._from_ground)
            self._from_ground = False
        elif self._ground_hold_z is not None and est.pos_ned_m[2] < self._ground_hold_z:
            # lifted off: the x, y feedback starts here, from the vehicle's state in the air
            self._ground_hold_z = None
            self._anchor(est, ref, lag)
            self._pending_bumpless = True
        elif self.governor.jumped(t_us, ref):
            # a velocity or acceleration step in y*: y* + δ starts continuous from the vehicle
            self._anchor(est, ref, lag, adaptive=True)
            self._pending_bumpless = True
        elif self.reanchor is not None and t_us - self._t_anchor_us >= self.holdoff_us:
            slack = self.reanchor + (abs(vr[0]) + abs(vr[1]) + abs(vr[2])) * lag
            d0 = self.governor.position_offset() if self.governor.active else (0.0, 0.0, 0.0)
            # measured against the governed reference
            far = max(abs(pm[i] - pr[i] - d0[i]) for i in range(3)) > slack
            if far:
                self._anchor(est, ref, lag, adaptive=True)
                self._pending_bumpless = True
        if self._pending_bumpless:
            self._t_anchor_us = t_us
        governed = self.governor.active
        pr, vr, ar, jr, sr = self.governor.governed(pr, vr, ar, jr, sr)
        l1, l2, l3, l4 = -lag, lag * lag / 2.0, -(lag**3) / 6.0, lag**4 / 24.0
        # errors e = y − y* in P (y and z flip)
        e = vec_ned_to_p((
            pm[0] - (pr[0] + l1 * vr[0] + l2 * ar[0] + l3 * jr[0] + l4 * sr[0]),
            pm[1] - (pr[1] + l1 * vr[1] + l2 * ar[1] + l3 * jr[1] + l4 * sr[1]),
            pm[2] - (pr[2] + l1 * vr[2] + l2 * ar[2] + l3 * jr[2] + l4 * sr[2]),
        ))
        yaw_ref_at_fix = ref.yaw_rad - ref.yaw_rate_rad_s * lag + ref.yaw_acc_rad_s2 * lag * lag / 2.0
        e_psi = yaw_ned_to_p(wrap_pi(est.heading_meas_rad - yaw_ref_at_fix))
        kd = self.drag_per_kg
        snap_p = vec_ned_to_p((sr[0] + kd[0] * jr[0], sr[1] + kd[1] * jr[1], sr[2] + kd[2] * jr[2]))
        ddpsi_ref_p = yaw_ned_to_p(ref.yaw_acc_rad_s2)

        if self._pending_bumpless:
            self._pending_bumpless = False
            self.bank.reset()  # the compensators' steady state for zero error (CompensatorBank.reset)

        # --- compensators (eq. 51 / Fig. 2), v = ff − (C x + D e) ------------------
        bank = self.bank
        if self.injected is not None:
            v = self._injected_snap(est, (pr, vr, ar, jr, sr), lag, e)
            if self._ground_hold_z is not None:  # on the ground: x, y feed-forward only
                v[0], v[1] = snap_p[0], snap_p[1]
        else:
            v = bank.snap(snap_p, e)
        tau_psi = bank.yaw(ddpsi_ref_p, e_psi)

        # --- input transformation (eq. 35) ---------------------------------------
        ddu, tau_th, tau_ph, g_n = invert(
            self.mass, self.u, self.du, th, ph, psi, dth, dph, dpsi, tau_psi,
            (v[0], v[1], v[2]), self.u_min, self.cguard * self.cguard,
        )
        # --- limits and anti-windup ----------------------------------------------
        sat_xy = False
        lim = self.max_tilt
        hi = self.kb1 * (lim - th) - self.kb2 * dth
        lo = -self.kb1 * (lim + th) - self.kb2 * dth
        if tau_th > hi:
            tau_th, sat_xy = hi, True
        elif tau_th < lo:
            tau_th, sat_xy = lo, True
        hi = self.kb1 * (lim - ph) - self.kb2 * dph
        lo = -self.kb1 * (lim + ph) - self.kb2 * dph
        if tau_ph > hi:
            tau_ph, sat_xy = hi, True
        elif tau_ph < lo:
            tau_ph, sat_xy = lo, True
        u0, du0 = self.u, self.du
        u1 = u0 + dt * du0 + 0.5 * dt * dt * ddu
        du1 = du0 + dt * ddu
        thrust = u0 + 0.5 * dt * du0 + dt * dt * ddu / 6.0  # mean of u over the period
        # motor lag: a first-order rotor τ is inverted exactly with u̇ (a state, no derivative)
        thrust += self.tau_motor * (du0 + 0.5 * dt * ddu)
        sat_u = False
        if u1 > self.u_max:  # the state stops at the limit, moving only back inside
            u1, du1, sat_u = self.u_max, min(du1, 0.0), True
        elif u1 < self.u_min:
            u1, du1, sat_u = self.u_min, max(du1, 0.0), True
        if thrust > self.u_max:  # the command (with its lead) is clipped on its own
            thrust, sat_u = self.u_max, True
        elif thrust < self.u_min:
            thrust, sat_u = self.u_min, True
        self.u, self.du = u1, du1

        # --- compensator state update (saturation-aware, see AntiWindup) ----------
        def applied() -> tuple[float, float, float]:
            # the snap the clipped inputs really give, Υ = N (ü, τθ, τφ) + B
            ddu_app = (du1 - du0) / dt if sat_u else ddu
            nm, bm = n_and_b(self.mass, max(u0, self.u_min), du0, th, ph, psi, dth, dph, dpsi, tau_psi)
            return tuple(nm[i][0] * ddu_app + nm[i][1] * tau_th + nm[i][2] * tau_ph + bm[i] for i in range(3))  # type: ignore[return-value]

        bank.update(e, e_psi, snap_p, v, sat_u, sat_xy, self._ground_hold_z is not None, applied)

        # --- rotational realisation (FRD) -----------------------------------------
        wd = body_acc_from_euler(roll, pitch_n, droll, dpitch_n, dyaw_n, *euler_p_to_ned(tau_ph, tau_th, tau_psi))
        wr = self.w_ref
        k = self.k_rate
        if k > 0.0:
            cmd = (wd[0] + k * (wr[0] - p_r), wd[1] + k * (wr[1] - q_r), wd[2] + k * (wr[2] - r_r))
            # ω_ref = ∫ω̇*, kept within ``rate_ref_band_rad_s`` of the measured rate: where the
            # body cannot follow (held by the ground, or the allocation saturated), an
            # unbounded ∫ω̇* winds up into torque demands that cut the collective thrust
            band = self.rate_band
            self.w_ref = [min(max(wr[0] + dt * wd[0], p_r - band), p_r + band),
                          min(max(wr[1] + dt * wd[1], q_r - band), q_r + band),
                          min(max(wr[2] + dt * wd[2], r_r - band), r_r + band)]
        else:
            cmd = wd
        torque = body_torque(self.inertia, cmd, (p_r, q_r, r_r))
        if self.tau_motor > 0.0 and self.cfg.torque_lag_lead:
            prev = self._last_torque
            self._last_torque = torque
            if prev is not None:
                k = self.tau_motor / dt
                torque = tuple(t + k * (t - tp) for t, tp in zip(torque, prev))  # type: ignore[assignment]

        status, reason = ControlStatus.OK, ""
        if g_n or g_pitch:
            status = ControlStatus.DEGRADED
            reason = "gpi: near a singularity (u → 0 or |φ|, |θ| → π/2): guard floors active"
        elif sat_u or sat_xy:
            status = ControlStatus.SATURATED
            reason = "gpi: " + ("thrust limit" if sat_u else "tilt limit") + " active, " + ("compensators frozen" if self.aw is AntiWindup.FREEZE else "anti-windup tracking")
        signals = (
            ("v_x", v[0]), ("v_y", v[1]), ("v_z", v[2]), ("v_psi", tau_psi),
            ("u_thrust_n", thrust), ("u_dot", self.du), ("u_ddot", ddu),
            ("tau_theta", tau_th), ("tau_phi", tau_ph),
            ("e_x_m", e[0]), ("e_y_m", e[1]), ("e_z_m", e[2]), ("e_psi_rad", e_psi),
            ("governor_active", 1.0 if governed else 0.0),
        )
        return ControlOutput(
            wrench=WrenchCommand(thrust_n=thrust, torque_frd_n_m=torque),
            status=status, reason=reason, target=ref, signals=signals,
        )

    def _track_acc(self, vel: tuple[float, float, float]) -> None:
        """The vehicle's acceleration (NED) for anchors (``anchor_acc_hz``): Δv̂/T, low-passed."""
        prev, self._vel_prev = self._vel_prev, vel
        if prev is not None:  # before a history, anchors take the model's acceleration
            a, k, f = self._acc_est or [0.0, 0.0, 0.0], self.acc_alpha, 1.0 / self.dt
            self._acc_est = [a[i] + k * ((vel[i] - prev[i]) * f - a[i]) for i in range(3)]  # type: ignore[operator]

    def _lag(self, t_us: int, t_meas_us: int) -> float:
        """Age (s) of a position measurement, the reference taken that far back (bounded)."""
        return min(max((t_us - t_meas_us) * 1e-6, 0.0), _MAX_FIX_AGE_S) if self.cfg.align_reference_to_fix else 0.0

    def _switch_source(self, e_meas: tuple[float, float, float], last: tuple[float, float, float]) -> None:
        """Stale-fix fallback (``GpiConfig.stale_fix_s``): the feedback changes between the raw
        fix and the fused position, which differ by the estimator's error. The step between the
        last tick's measured error and this one's goes into the governor's position offset: the
        compensators see a continuous error (their states, the wind, a weak rotor, kept) and
        the step is taken out along the governor's C⁴ response."""
        self.governor.shift((e_meas[0] - last[0], e_meas[1] - last[1], e_meas[2] - last[2]))

    def _anchor(self, est: StateEstimate, ref: FlatReference, lag: float, on_ground: bool = False,
                adaptive: bool = False) -> None:
        """Start the reference governor: δ = (vehicle − reference) in position, velocity,
        acceleration and jerk, so y* + δ starts where the vehicle is. Position and velocity go
        into the slow chain, acceleration and jerk into the fast one (``governor_fast_rad_s``).
        Position: the fix brought forward by the estimator's velocity over its age. Jerk, and
        the acceleration until the velocity has a history (``_track_acc``), from the model and
        the controller's own states (``_model_acc_jerk_ned``, no differentiation). On the
        ground (after the spool-up) the vehicle is at rest: the ground carries the difference
        between weight and thrust, so acceleration and jerk are 0. ``adaptive`` (a jump in y*,
        an error beyond ``reanchor_error_m``): the return's rate is chosen for this offset
        (``governor_max_rad_s``); engagement returns at ``governor_rad_s``."""
        pm = est.pos_ned_m if self.filtered else est.pos_meas_ned_m
        v = est.vel_ned_m_s
        acc, jk = self._model_acc_jerk_ned(est)
        if self._acc_est is not None and not on_ground:  # the vehicle's, not the thrust's
            acc = (self._acc_est[0], self._acc_est[1], self._acc_est[2])
        if on_ground:
            acc, jk, v = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        r = ref
        self.governor.anchor(
            (pm[0] + v[0] * lag - r.pos_ned_m[0], pm[1] + v[1] * lag - r.pos_ned_m[1], pm[2] + v[2] * lag - r.pos_ned_m[2]),
            (v[0] - r.vel_ned_m_s[0], v[1] - r.vel_ned_m_s[1], v[2] - r.vel_ned_m_s[2]),
            (acc[0] - r.acc_ned_m_s2[0], acc[1] - r.acc_ned_m_s2[1], acc[2] - r.acc_ned_m_s2[2]),
            (jk[0] - r.jerk_ned_m_s3[0], jk[1] - r.jerk_ned_m_s3[1], jk[2] - r.jerk_ned_m_s3[2]),
            math.hypot(r.acc_ned_m_s2[0], r.acc_ned_m_s2[1]) if adaptive else None,
        )

    def _model_acc_jerk_ned(self, est: StateEstimate) -> tuple[tuple[float, float, float], tuple[float, float, float]]:
        """The vehicle's acceleration and jerk (NED) from the model with the controller's own
        thrust states and the estimated attitude and rates, no differentiation:
        p̈ = g e₃ − (u/m) R e₃, p⃛ = R (−(u/m) q, (u/m) p, −u̇/m); with ``derivatives:
        estimated`` also the drag the model knows, −(D/m) ṗ (ṗ the estimator's) and −(D/m) p̈,
        so the injected states are those of the chain the loop was designed on."""
        q = est.q_ned_frd
        p, qr, _ = est.rate_frd_rad_s
        um = self.u / self.mass
        f = quat_rotate(q, (0.0, 0.0, -um))
        jk = quat_rotate(q, (-um * qr, um * p, -self.du / self.mass))
        acc = (f[0], f[1], f[2] + self.g)
        if self.injected is not None:
            kd, v = self.drag_per_kg, est.vel_ned_m_s
            acc = (acc[0] - kd[0] * v[0], acc[1] - kd[1] * v[1], acc[2] - kd[2] * v[2])
            jk = (jk[0] - kd[0] * acc[0], jk[1] - kd[1] * acc[1], jk[2] - kd[2] * acc[2])
        return acc, jk

    def _injected_snap(self, est: StateEstimate, ref: tuple, lag: float, e: tuple[float, float, float]) -> list[float]:
        """Υ per axis (P) of ``derivatives: estimated`` (see design.Derivatives):
        y*⁽⁴⁾ + (D/m) p̂⃛ − (k₋₁ ∫e + k₀ e + k₁ ė + k₂ ë + k₃ e⃛), e and ė from the fused
        estimate against the (governed) reference at the estimate's instant, ë and e⃛ from
        ``_model_acc_jerk_ned``. The drag is fed forward on the vehicle's own jerk, so the
        chain seen by the feedback is exactly y⁽⁴⁾ = Υ − (D/m) y⃛ + (D/m) p̂⃛ = Υ."""
        _, vr, ar, jr, sr = ref  # the governed reference at t (e is already taken at the estimate's instant)
        vm = est.vel_ned_m_s
        acc, jk = self._model_acc_jerk_ned(est)
        l2 = lag * lag / 2.0
        ev = vec_ned_to_p(tuple(vm[i] - (vr[i] - lag * ar[i] + l2 * jr[i]) for i in range(3)))
        ea = vec_ned_to_p(tuple(acc[i] - ar[i] for i in range(3)))
        ej = vec_ned_to_p(tuple(jk[i] - jr[i] for i in range(3)))
        kd = self.drag_per_kg
        ff = vec_ned_to_p(tuple(sr[i] + kd[i] * jk[i] for i in range(3)))
        return self.bank.injected_snap(ff, e, ev, ea, ej)
