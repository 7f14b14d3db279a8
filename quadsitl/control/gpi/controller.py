"""The GPI trajectory-tracking controller (Fernández-Caballero et al. 2015), one step per tick.

Signal flow (frame P = NWU/FLU inside, see ``frames.py``; NED/FRD at the edges):

1. Feedback, as the sensors deliver it — no derivative observer:
   - position: ``est.pos_meas_ned_m`` (the latest raw fix) → errors e_x, e_y, e_z of eq. 51;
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
   ``design.py``): Υ = y*⁽⁴⁾ − C(s) e per axis; τψ = ψ̈* − C_ψ(s) e_ψ. The feed-forward
   y*⁽⁴⁾, ψ̈* is the reference at the control instant.
3. Input transformation (eq. 35, yaw-aware): (ü, τθ, τφ) = N⁻¹(Υ − B).
   With ``drag_ned_n_s_m`` the feed-forward also carries the linear drag: y*⁽⁴⁾ + (D/m) y*⃛.
4. Limits: τθ, τφ braked by a tilt barrier (the Euler angle cannot pass the tilt limit); u kept
   in [u_min, u_max] (u̇ zeroed at the stop). While a limit acts, the compensator states are
   corrected by the input the limits let through (observer-form anti-windup, ``AntiWindup``
   in design.py; ``freeze`` is the old conditional integration) and the status says SATURATED.
5. Dynamic extension: u, u̇ integrated exactly over the period (ü held); the thrust sent is
   the mean of u over the coming period, led by the model's rotor time constant τ_m:
   u + τ_m u̇ inverts a first-order motor lag exactly, with u̇ a state (no differentiation).
6. Rotational realisation, body FRD: ω̇* = W(φ, θ) η̈* + Ẇ η̇ (η̈* = commanded Euler accelerations),
   then an inner body-rate loop following ω_ref = ∫ω̇*: τ = J (ω̇* + k_ω (ω_ref − ω)) + ω × Jω.
   With k_ω = 0 this is the paper's plain "torques are angular accelerations" through J.
   ω_ref stays within ``rate_ref_band_rad_s`` of ω (no wind-up where the body cannot turn).
   Optionally (``torque_lag_lead``, off) the torque is led by the difference of successive
   torque commands.

Fix scheduling (``fix_schedule``): with a profile that names no preset, the ``gps`` preset
is flown until the position fixes prove motion-capture fast; hand-overs keep the governed
reference (``_take_over``).
7. WrenchCommand(thrust, torque) → the shared allocation (``quadsitl.control.allocation``).

Guards: u below u_min and |φ|, |θ| beyond ``singular_guard_rad`` use floors in N⁻¹ and W⁻¹
(status DEGRADED, reason says which). Engagement is bumpless: u = the thrust being commanded,
u̇ = 0, ω_ref = ω, the reference governor (below) anchored on the vehicle so the error is
zero, and the compensator states zero (their steady state for zero error). Engaged below
half the weight (on the ground, rotors idle), the controller first spools the thrust up to 0.95·m·g along a smoothstep (rates damped, no
position feedback), waits there while the reference rests on the ground, and engages the
GPI from that thrust when the reference starts to move — N is singular at u = 0. Engaged at
low thrust but more than ``ground_clearance_m`` above home (a scenario that starts in the
air, where no thrust was commanded yet), it starts from u = m·g directly.

Reference governor (not in the paper): at engagement, and whenever the position error
exceeds ``reanchor_error_m``, the GPI tracks y* + δ, where δ starts at the vehicle's offset
from the reference (position from the fix, velocity from the estimator, acceleration and
jerk from the model with u, u̇, attitude and rates) and decays along two C⁴ fourth-order
responses: position and velocity at ``governor_rad_s``, acceleration and jerk at the faster
``governor_fast_rad_s`` (they are the previous controller's momentary attitude motion).
Without it a metre of error saturates the 7th-order loop, which then diverges;
with it the compensators only ever see small errors. Near the reference δ is zero and the
controller is exactly the paper's.
"""

from __future__ import annotations

import math
from collections.abc import Callable

from firmware_sim.rotations import quat_rotate, quat_to_euler, wrap_pi
from mission.flat_reference import FlatReference
from quadsitl.control.base import ControlOutput, ControlStatus, WrenchCommand
from quadsitl.control.gpi.design import (
    AntiWindup,
    Derivatives,
    DiscreteCompensator,
    GpiConfig,
    PositionFeedback,
    anti_windup_gain,
    design_axis,
    design_injected,
    governor_transition,
)
from quadsitl.control.gpi.flatness import body_acc_from_euler, euler_rates, invert, n_and_b
from quadsitl.control.gpi.frames import euler_ned_to_p, euler_p_to_ned, vec_ned_to_p, yaw_ned_to_p
from quadsitl.control.model import VehicleModel
from quadsitl.estimation.estimate import StateEstimate

_MAX_FIX_AGE_S = 0.2


def compensator_kernels(c: DiscreteCompensator) -> tuple[Callable, Callable]:
    """``(output(x, e), advance(x, e, dt))`` of ``c``: v = C x + D e and the δ-form update
    x⁺ = x + T (A x + B e), as straight-line code with the coefficients as literals.

    As loops over their rows the four compensators cost ≈ 2.6 µs more per step (20.5 →
    17.9 µs, bench/bench_gpi.py's step cost); each sum here runs left to right from 0.0, as
    such a loop would, so the results are the same bits (a test compares them).
    """
    n = len(c.b)

    def dot(row: tuple[float, ...]) -> str:
        return "0.0" + "".join(f" + {a!r} * x[{j}]" for j, a in enumerate(row))

    out = f"def output(x, e):\n    return {dot(c.c)} + {c.d!r} * e\n"
    rows = ", ".join(f"x[{i}] + dt * ({dot(c.a[i])} + {c.b[i]!r} * e)" for i in range(n))
    adv = f"def advance(x, e, dt):\n    return [{rows}]\n"
    ns: dict = {}
    exec(compile(out + adv, "<quadsitl.control.gpi compensator>", "exec"), ns)  # noqa: S102 - our own text
    return ns["output"], ns["advance"]


def drag_ned_feedforward(model: VehicleModel) -> tuple[float, float, float]:
    """The model's body linear drag as ``drag_ned_n_s_m`` (per NED axis): near level flight,
    the horizontal coefficient averaged over forward and right so it does not depend on yaw."""
    fx, fy, fz = model.linear_drag_frd_n_s_m
    return (0.5 * (fx + fy), 0.5 * (fx + fy), fz)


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
        # estimated-state injection (Derivatives.ESTIMATED): x, y, z are state feedback on
        # (∫e, e, ė, ë, e⃛) and only yaw keeps a compensator
        self.injected = None
        yaw = design_axis(cfg.yaw, 3, dt_s, cfg.discretisation, f"{path}.yaw")
        if cfg.derivatives is Derivatives.ESTIMATED:
            self.injected = (
                design_injected(cfg.x, dt_s, f"{path}.x"),
                design_injected(cfg.y, dt_s, f"{path}.y"),
                design_injected(cfg.z, dt_s, f"{path}.z", thrust_mean=True),
            )
            self.comps: tuple[DiscreteCompensator, ...] = (yaw,)
        else:
            self.comps = (
                design_axis(cfg.x, 7, dt_s, cfg.discretisation, f"{path}.x"),
                design_axis(cfg.y, 7, dt_s, cfg.discretisation, f"{path}.y"),
                design_axis(cfg.z, 7, dt_s, cfg.discretisation, f"{path}.z", thrust_mean=True),
                yaw,
            )
        # compensator states per axis x, y, z, ψ (injected: the integral of e, then ψ's)
        self._xc_len = (1, 1, 1, len(yaw.b)) if self.injected else tuple(len(c.b) for c in self.comps)
        kernels = [compensator_kernels(c) for c in self.comps]
        self._out = tuple(k[0] for k in kernels)
        self._adv = tuple(k[1] for k in kernels)
        self._out_psi, self._adv_psi = kernels[-1]
        self.aw = cfg.anti_windup
        self.aw_gain = () if self.injected else tuple(anti_windup_gain(c, cfg.anti_windup_rad_s) for c in self.comps[:3])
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
        self.tau_motor = (
            sum(r.time_constant_s for r in model.rotors) / len(model.rotors) if cfg.motor_lag_lead else 0.0
        )
        self.filtered = cfg.position_feedback is PositionFeedback.FILTERED
        drag = cfg.drag_ned_n_s_m if cfg.drag_ned_n_s_m is not None else drag_ned_feedforward(model)
        self.drag_per_kg = tuple(d / model.mass_kg for d in drag)
        # two chains per axis: (position, velocity) back at ω_s, (acceleration, jerk) out at ω_f
        ws = cfg.governor_rad_s
        wf = cfg.governor_fast_rad_s if cfg.governor_fast_rad_s is not None else ws
        self.gov_phi = (governor_transition(ws, dt_s), governor_transition(wf, dt_s))
        # (s + ω)⁴ = s⁴ + a₃s³ + … + a₀, as (a₀, a₁, a₂, a₃), slow chain then fast chain
        self.gov_a = tuple((w**4, 4.0 * w**3, 6.0 * w**2, 4.0 * w) for w in (ws, wf))
        self.n_anchors = 0
        self._reset(0.0)
        self._fix_t_us: int | None = None
        self._fix_gaps_us: list[int] = []
        self._on_slow = slow_fix is not None
        self._last_thrust = 0.0

    # ------------------------------------------------------------------ state
    def _reset(self, thrust_n: float) -> None:
        self.u = thrust_n
        self.du = 0.0
        self.xc: list[list[float]] = [[0.0] * n for n in self._xc_len]
        self.w_ref = [0.0, 0.0, 0.0]
        self.spool: tuple[float, float, int] | None = None  # (from N, duration s, start µs)
        self._pending_bumpless = False
        self._from_ground = False
        self._last_torque: tuple[float, float, float] | None = None
        # derivatives: estimated, engaged from the ground: the height (NED z) to climb past
        # before the x, y feedback acts (see GpiConfig.lift_off_m); None: not holding
        self._ground_hold_z: float | None = None
        # per NED axis (δ, δ̇, δ̈, δ⃛) of the slow chain, then of the fast one; None: inactive
        self.gov: list[list[float]] | None = None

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
        self.gov = None if other.gov is None else [list(g) for g in other.gov]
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
        return slow.step(t_us, est, ref) if want_slow else self._own_step(t_us, est, ref)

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
        tq = self._torque((-k * p, -k * q, -k * r), (p, q, r))
        self.u = thrust
        return ControlOutput(
            wrench=WrenchCommand(thrust_n=thrust, torque_frd_n_m=tq),
            status=ControlStatus.DEGRADED,
            reason="gpi: on the ground, thrust spooled towards m·g, waiting for the reference to move (N is singular at u = 0)",
            target=ref,
            signals=(("u_thrust_n", thrust), ("u_dot", 0.0), ("spool", tau)),
        )

    def _torque(self, wdot: tuple[float, float, float], w: tuple[float, float, float]) -> tuple[float, float, float]:
        """τ = J ω̇ + ω × J ω (body FRD)."""
        j = self.inertia
        a0, a1, a2 = wdot
        p, q, r = w
        h0 = j[0][0] * p + j[0][1] * q + j[0][2] * r
        h1 = j[1][0] * p + j[1][1] * q + j[1][2] * r
        h2 = j[2][0] * p + j[2][1] * q + j[2][2] * r
        return (
            j[0][0] * a0 + j[0][1] * a1 + j[0][2] * a2 + q * h2 - r * h1,
            j[1][0] * a0 + j[1][1] * a1 + j[1][2] * a2 + r * h0 - p * h2,
            j[2][0] * a0 + j[2][1] * a1 + j[2][2] * a2 + p * h1 - q * h0,
        )

    def _gpi_step(self, t_us: int, est: StateEstimate, ref: FlatReference) -> ControlOutput:
        dt = self.dt
        # --- feedback (NED/FRD → P) ------------------------------------------------
        roll, pitch_n, yaw_n = quat_to_euler(est.q_ned_frd)
        p_r, q_r, r_r = est.rate_frd_rad_s
        droll, dpitch_n, dyaw_n, g_pitch = euler_rates(roll, pitch_n, p_r, q_r, r_r, self.cguard)
        ph, th, psi = euler_ned_to_p(roll, pitch_n, yaw_n)
        dph, dth, dpsi = euler_ned_to_p(droll, dpitch_n, dyaw_n)
        # reference at the fix's timestamp (feedback) and at t (feed-forward)
        if self.filtered:  # ablation: the estimator's filtered position, valid at its t_us
            pm, t_meas = est.pos_ned_m, est.t_us
        else:  # the paper's way: the latest raw fix, as the sensor delivered it
            pm, t_meas = est.pos_meas_ned_m, est.pos_meas_t_us
        lag = (t_us - t_meas) * 1e-6 if self.cfg.align_reference_to_fix else 0.0
        lag = min(max(lag, 0.0), _MAX_FIX_AGE_S)
        pr, vr, ar, jr, sr = ref.pos_ned_m, ref.vel_ned_m_s, ref.acc_ned_m_s2, ref.jerk_ned_m_s3, ref.snap_ned_m_s4
        if self._pending_bumpless:
            self._anchor(est, ref, lag, self._from_ground)
            self._from_ground = False
        elif self._ground_hold_z is not None and est.pos_ned_m[2] < self._ground_hold_z:
            # lifted off: the x, y feedback starts here, from the vehicle's state in the air
            self._ground_hold_z = None
            self._anchor(est, ref, lag)
            self._pending_bumpless = True
        elif self.reanchor is not None and t_us - self._t_anchor_us >= self.holdoff_us:
            g = self.gov
            slack = self.reanchor + (abs(vr[0]) + abs(vr[1]) + abs(vr[2])) * lag
            if g is None:
                far = max(abs(pm[0] - pr[0]), abs(pm[1] - pr[1]), abs(pm[2] - pr[2])) > slack
            else:  # measured against the governed reference
                far = max(abs(pm[i] - pr[i] - g[i][0] - g[i][4]) for i in range(3)) > slack
            if far:
                self._anchor(est, ref, lag)
                self._pending_bumpless = True
        if self._pending_bumpless:
            self._t_anchor_us = t_us
        gov = self.gov
        if gov is not None:
            (a0, a1, a2, a3), (b0, b1, b2, b3) = self.gov_a
            d = [(g[0] + g[4], g[1] + g[5], g[2] + g[6], g[3] + g[7],
                  -(a0 * g[0] + a1 * g[1] + a2 * g[2] + a3 * g[3] + b0 * g[4] + b1 * g[5] + b2 * g[6] + b3 * g[7]))
                 for g in gov]
            pr = (pr[0] + d[0][0], pr[1] + d[1][0], pr[2] + d[2][0])
            vr = (vr[0] + d[0][1], vr[1] + d[1][1], vr[2] + d[2][1])
            ar = (ar[0] + d[0][2], ar[1] + d[1][2], ar[2] + d[2][2])
            jr = (jr[0] + d[0][3], jr[1] + d[1][3], jr[2] + d[2][3])
            sr = (sr[0] + d[0][4], sr[1] + d[1][4], sr[2] + d[2][4])
            self._advance_governor()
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
            self._bumpless()

        # --- compensators (eq. 51 / Fig. 2), v = ff − (C x + D e) ------------------
        out, xc = self._out, self.xc
        if self.injected is not None:
            v = self._injected_snap(est, (pr, vr, ar, jr, sr), lag, e)
            if self._ground_hold_z is not None:  # on the ground: x, y feed-forward only
                v[0], v[1] = snap_p[0], snap_p[1]
        else:
            v = [snap_p[i] - out[i](xc[i], e[i]) for i in range(3)]
        tau_psi = ddpsi_ref_p - self._out_psi(xc[3], e_psi)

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
        adv = self._adv
        if self.injected is not None:
            # the integral stops while a limit acts (the damping is in the measured states)
            hold = self._ground_hold_z is not None
            for i in range(3):
                if not (sat_u or (i < 2 and (sat_xy or hold))):
                    xc[i] = [xc[i][0] + dt * e[i]]
        elif (sat_u or sat_xy) and self.aw is AntiWindup.OBSERVER:
            # the snap the clipped inputs really give, Υ = N (ü, τθ, τφ) + B, and from it
            # the compensator output that corresponds: w_applied = y*⁽⁴⁾ − Υ_applied
            ddu_app = (du1 - du0) / dt if sat_u else ddu
            nm, bm = n_and_b(self.mass, max(u0, self.u_min), du0, th, ph, psi, dth, dph, dpsi, tau_psi)
            for i in range(3):
                ups = nm[i][0] * ddu_app + nm[i][1] * tau_th + nm[i][2] * tau_ph + bm[i]
                corr = (snap_p[i] - ups) - (snap_p[i] - v[i])  # w_applied − w
                x = adv[i](xc[i], e[i], dt)
                lg = self.aw_gain[i]
                xc[i] = [x[j] + dt * lg[j] * corr for j in range(len(x))]
        else:
            for i in range(3):
                if self.aw is AntiWindup.FREEZE and (sat_u or (sat_xy and i < 2)):
                    continue
                xc[i] = adv[i](xc[i], e[i], dt)
        xc[3] = self._adv_psi(xc[3], e_psi, dt)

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
        torque = self._torque(cmd, (p_r, q_r, r_r))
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
            ("governor_active", 0.0 if self.gov is None else 1.0),
        )
        return ControlOutput(
            wrench=WrenchCommand(thrust_n=thrust, torque_frd_n_m=torque),
            status=status, reason=reason, target=ref, signals=signals,
        )

    def _anchor(self, est: StateEstimate, ref: FlatReference, lag: float, on_ground: bool = False) -> None:
        """Start the reference governor: δ = (vehicle − reference) in position, velocity,
        acceleration and jerk, so the governed reference y* + δ starts where the vehicle is.
        Position and velocity go into the slow chain, acceleration and jerk into the fast one
        (``governor_fast_rad_s``): their sum starts at the vehicle's offset in all four.

        Position is the fix brought forward by the estimator's velocity over its age;
        acceleration and jerk come from the model and the controller's own states
        (p̈ = g e₃ − (u/m) R e₃, p⃛ = R (−(u/m) q, (u/m) p, −u̇/m)), no differentiation.
        Only this start uses the estimator's velocity; the GPI feedback never does. On the
        ground (engaging after the spool-up) the vehicle is at rest: the ground, not the model,
        carries the difference between weight and thrust, so acceleration and jerk are 0."""
        pm = est.pos_ned_m if self.filtered else est.pos_meas_ned_m
        v = est.vel_ned_m_s
        acc, jk = self._model_acc_jerk_ned(est)
        if on_ground:
            acc, jk, v = (0.0, 0.0, 0.0), (0.0, 0.0, 0.0), (0.0, 0.0, 0.0)
        self.gov = [
            [pm[i] + v[i] * lag - ref.pos_ned_m[i], v[i] - ref.vel_ned_m_s[i], 0.0, 0.0,
             0.0, 0.0, acc[i] - ref.acc_ned_m_s2[i], jk[i] - ref.jerk_ned_m_s3[i]]
            for i in range(3)
        ]
        self.n_anchors += 1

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
        out = []
        for i in range(3):
            k = self.injected[i].k  # type: ignore[index]
            out.append(ff[i] - (k[0] * self.xc[i][0] + k[1] * e[i] + k[2] * ev[i] + k[3] * ea[i] + k[4] * ej[i]))
        return out

    def _advance_governor(self) -> None:
        """δ⁺ = Φ δ per chain (exact discretisation of δ⁽⁴⁾ = −(a₃δ⃛ + a₂δ̈ + a₁δ̇ + a₀δ));
        off once spent."""
        ps, pf = self.gov_phi
        gov = self.gov
        assert gov is not None
        big = 0.0
        for i in range(3):
            g = gov[i]
            n = [ps[r][0] * g[0] + ps[r][1] * g[1] + ps[r][2] * g[2] + ps[r][3] * g[3] for r in range(4)]
            n += [pf[r][0] * g[4] + pf[r][1] * g[5] + pf[r][2] * g[6] + pf[r][3] * g[7] for r in range(4)]
            gov[i] = n
            big = max(big, *map(abs, n))
        if big < 1e-9:
            self.gov = None

    def _bumpless(self) -> None:
        """Compensator states at engagement: zero. The governor has just anchored the
        reference on the vehicle, so the error is zero, and a compensator that has always
        seen zero error is in its steady state: the consistent initial condition. (A state
        chosen to cancel B instead excites the compensator's own modes: a transient that,
        at 8 rad/s, the limits cannot follow.)"""
        self.xc = [[0.0] * n for n in self._xc_len]
