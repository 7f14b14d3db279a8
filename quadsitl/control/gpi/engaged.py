"""The GPI controller the flight stack flies: the readable ``GpiController`` with its engaged
step through the kernel ``kernel.gpi_step`` (compiled at set-up, ``quadsitl.kernels``).

``step_wrench`` (what the stack calls per tick, as it does the PID's) returns the wrench as
four floats and keeps the kernel's result; ``last_output`` builds the ``ControlOutput`` when
telemetry or logging reads it. ``step`` stays the reference's step, on the attributes: tests
and analyses that set a state (``u``, ``bank.xc``, …) and step it get the readable
controller, whatever the kernel.

Where the state lives: in the kernel's array ``st`` while the kernel flies, in the
controller's own attributes (``u``, ``bank.xc``, ``governor.state``, …) while the Python
step does. The kernel bails *before changing anything* on the ticks it leaves to the
reference (anchors, a change of source, see ``kernel.py``); the state is then copied back
(``_to_objects``), the reference's step flies that tick, and the next kernel tick copies it
into the array again (``_to_array``): rare ticks, so the copies cost nothing per tick. Any
other entry of the reference (``engage``, a fix-schedule hand-over) first brings the state
back into the objects.

With ``QUADSITL_JIT=0`` (``quadsitl.kernels.jit_enabled``) every tick is the reference's
Python step: a flight with and without compiling flies the same bits (tests compare them).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from mission.flat_reference import FlatReference
from quadsitl.control.base import ControlOutput, ControlStatus, WrenchCommand
from quadsitl.control.gpi import kernel as K
from quadsitl.control.gpi.config import AntiWindup, GpiConfig
from quadsitl.control.gpi.controller import GpiController
from quadsitl.control.model import VehicleModel
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.kernels import compiled, jit_enabled

# ``_own_step``'s return when the kernel flew the tick (its result is in ``_r``)
_KERNEL_FLEW = ControlOutput(wrench=WrenchCommand(thrust_n=0.0, torque_frd_n_m=(0.0, 0.0, 0.0)))
_AW_CODE = {AntiWindup.OBSERVER: K.AW_OBSERVER, AntiWindup.FREEZE: K.AW_FREEZE, AntiWindup.NONE: K.AW_NONE}
_SINGULAR = "gpi: near a singularity (u → 0 or |φ|, |θ| → π/2): guard floors active"


def _flag(x: object) -> float:
    return 0.0 if x is None else 1.0


class EngagedGpi(GpiController):
    def __init__(self, model: VehicleModel, cfg: GpiConfig, dt_s: float, path: str = "controller_profile",
                 slow_fix: GpiController | None = None) -> None:
        super().__init__(model, cfg, dt_s, path, slow_fix)
        self._in_array = False  # where the state is: the array ``st`` or the attributes
        self._r: tuple = ()  # the kernel's last wrench (``kernel.gpi_step``)
        self._last: tuple[Any, ControlOutput, FlatReference | None] = (self, _KERNEL_FLEW, None)
        self._kernel: Any = None
        self._use_kernel = False  # this tick: step_wrench's (the kernel) or step's (the reference)
        if jit_enabled():
            self._C = self._constants()
            self._st = np.zeros(K.N_STATE)
            K.register()
            warm = (0, 0, 0, 0.0, 0.0, -1.0, 0.0, 0.0, -1.0, 0.0, 0.0, 0.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0,
                    0.0, 0.0, -1.0) + (0.0,) * 15 + (self._C, self._st.copy())
            self._kernel = compiled(K.gpi_step, *warm, one_signature=True)

    def _constants(self) -> np.ndarray:
        """``C`` of ``kernel.py`` from this controller's set-up."""
        cfg, C = self.cfg, np.zeros(K.N_CONST)
        C[K.C_DT], C[K.C_MASS], C[K.C_G], C[K.C_UMIN], C[K.C_UMAX] = self.dt, self.mass, self.g, self.u_min, self.u_max
        C[K.C_TILT], C[K.C_CGUARD], C[K.C_KB1], C[K.C_KB2] = self.max_tilt, self.cguard, self.kb1, self.kb2
        C[K.C_KRATE], C[K.C_BAND], C[K.C_HOLDOFF_US], C[K.C_TAU_M] = self.k_rate, self.rate_band, self.holdoff_us, self.tau_motor
        C[K.C_REANCHOR_ON], C[K.C_REANCHOR] = _flag(self.reanchor), self.reanchor or 0.0
        C[K.C_ACC_ON], C[K.C_ACC_ALPHA] = _flag(self.acc_alpha), self.acc_alpha or 0.0
        C[K.C_FILTERED] = float(self.filtered)
        C[K.C_STALE_ON], C[K.C_STALE_US] = _flag(self.stale_us), self.stale_us or 0
        C[K.C_DRAG:K.C_DRAG + 3] = self.drag_per_kg
        C[K.C_J:K.C_J + 9] = [self.inertia[i][j] for i in range(3) for j in range(3)]
        C[K.C_INJECTED], C[K.C_AW] = _flag(self.injected), _AW_CODE[self.aw]
        C[K.C_TQ_LEAD], C[K.C_ALIGN] = float(cfg.torque_lag_lead), float(cfg.align_reference_to_fix)
        gov = self.governor
        C[K.C_JUMP_ON], C[K.C_JUMP_V], C[K.C_JUMP_A] = _flag(gov.jump_v), gov.jump_v or 0.0, gov.jump_a
        C[K.C_JUMP_P_ON], C[K.C_JUMP_P] = _flag(gov.jump_p), gov.jump_p or 0.0
        bank = self.bank
        rows = C[K.C_K:K.C_KI].reshape(4, K.K_COLS)  # a view: written into C
        axes = (3,) if self.injected is not None else (0, 1, 2, 3)
        for i in axes:
            c = bank.comps[-1] if i == 3 else bank.comps[i]
            n = len(c.b)
            assert n <= K.NMAX, f"a compensator of {n} states (kernel.NMAX is {K.NMAX})"
            r = rows[i]
            r[K.K_N], r[K.K_D] = n, c.d
            r[K.K_B:K.K_B + n], r[K.K_C:K.K_C + n] = c.b, c.c
            if i < 3 and bank.aw_gain:
                r[K.K_L:K.K_L + n] = bank.aw_gain[i]
            for j in range(n):
                r[K.K_A + K.NMAX * j:K.K_A + K.NMAX * j + n] = c.a[j]
        if self.injected is not None:
            for i in range(3):
                rows[i, K.K_N] = 1.0
                C[K.C_KI + 5 * i:K.C_KI + 5 * i + 5] = self.injected[i].k
        return C

    # ------------------------------------------------------------------ state: objects ↔ array
    def _to_array(self) -> None:
        st = self._st
        st[:] = 0.0
        st[K.S_U], st[K.S_DU] = self.u, self.du
        st[K.S_WREF:K.S_WREF + 3] = self.w_ref
        st[K.S_ON_FUSED] = float(self._on_fused)
        for ok, slot, val in ((K.S_EMEAS_OK, K.S_EMEAS, self._e_meas), (K.S_VPREV_OK, K.S_VPREV, self._vel_prev),
                              (K.S_ACC_OK, K.S_ACC, self._acc_est), (K.S_LTQ_OK, K.S_LTQ, self._last_torque)):
            if val is not None:
                st[ok], st[slot:slot + 3] = 1.0, val
        if self._ground_hold_z is not None:
            st[K.S_HOLD_OK], st[K.S_HOLD_Z] = 1.0, self._ground_hold_z
        st[K.S_T_ANCHOR] = self._t_anchor_us
        gov = self.governor
        if gov.state is not None:
            st[K.S_GOV_OK] = 1.0
            st[K.S_GOV:K.S_GOV + 24] = [x for g in gov.state for x in g]
        if gov._prev_ref is not None:
            t, p, v, a, j = gov._prev_ref
            st[K.S_PREV_OK], st[K.S_PREV] = 1.0, t
            st[K.S_PREV + 1:K.S_PREV + 13] = (*p, *v, *a, *j)
        (ps, pf), (a_s, a_f) = gov.phi, gov.a
        st[K.S_PHI_S:K.S_PHI_S + 16] = [x for row in ps for x in row]
        st[K.S_PHI_F:K.S_PHI_F + 16] = [x for row in pf for x in row]
        st[K.S_A_S:K.S_A_S + 4], st[K.S_A_F:K.S_A_F + 4] = a_s, a_f
        for i, xc in enumerate(self.bank.xc):
            st[K.S_XC + K.NMAX * i:K.S_XC + K.NMAX * i + len(xc)] = xc
        self._in_array = True

    def _to_objects(self) -> None:
        """The array's state back into the attributes (Python floats, as the reference keeps them)."""
        if not self._in_array:
            return
        self._in_array = False
        st = self._st.tolist()

        def vec(ok: int, slot: int) -> tuple[float, float, float] | None:
            return (st[slot], st[slot + 1], st[slot + 2]) if st[ok] > 0.5 else None

        self.u, self.du = st[K.S_U], st[K.S_DU]
        self.w_ref = st[K.S_WREF:K.S_WREF + 3]
        self._on_fused = st[K.S_ON_FUSED] > 0.5
        self._e_meas, self._vel_prev = vec(K.S_EMEAS_OK, K.S_EMEAS), vec(K.S_VPREV_OK, K.S_VPREV)
        acc = vec(K.S_ACC_OK, K.S_ACC)
        self._acc_est = None if acc is None else list(acc)
        self._last_torque = vec(K.S_LTQ_OK, K.S_LTQ)
        self._ground_hold_z = st[K.S_HOLD_Z] if st[K.S_HOLD_OK] > 0.5 else None
        self._t_anchor_us = int(st[K.S_T_ANCHOR])
        gov, g = self.governor, K.S_GOV
        gov.state = [st[g + 8 * i:g + 8 * i + 8] for i in range(3)] if st[K.S_GOV_OK] > 0.5 else None
        if st[K.S_PREV_OK] > 0.5:
            p = K.S_PREV
            gov._prev_ref = (int(st[p]), tuple(st[p + 1:p + 4]), tuple(st[p + 4:p + 7]), tuple(st[p + 7:p + 10]),
                             tuple(st[p + 10:p + 13]))  # type: ignore[assignment]
        self.bank.xc = [st[K.S_XC + K.NMAX * i:K.S_XC + K.NMAX * i + len(xc)] for i, xc in enumerate(self.bank.xc)]

    # ------------------------------------------------------------------ the reference's entries
    def engage(self, t_us: int, est: StateEstimate, thrust_n: float) -> None:
        self._to_objects()
        if isinstance(self.slow_fix, EngagedGpi):
            self.slow_fix._to_objects()
        super().engage(t_us, est, thrust_n)

    def _take_over(self, other: GpiController) -> None:
        self._to_objects()
        if isinstance(other, EngagedGpi):
            other._to_objects()
        super()._take_over(other)

    def _own_step(self, t_us: int, est: StateEstimate, ref: FlatReference) -> ControlOutput:
        """The kernel where it flies this tick (returns ``_KERNEL_FLEW``, the result in
        ``_r``), else the reference's step."""
        kernel = self._kernel
        if self._use_kernel and kernel is not None and self.spool is None and not self._pending_bumpless:
            if not self._in_array:
                self._to_array()
            # the floats star-unpacked into the call: cheaper than unpacking them first
            r = kernel(t_us, est.t_us, est.pos_meas_t_us, *est.pos_ned_m, *est.pos_meas_ned_m, *est.vel_ned_m_s,
                       *est.q_ned_frd, *est.rate_frd_rad_s, est.heading_meas_rad, *ref.pos_ned_m, *ref.vel_ned_m_s,
                       *ref.acc_ned_m_s2, *ref.jerk_ned_m_s3, *ref.snap_ned_m_s4, ref.yaw_rad, ref.yaw_rate_rad_s,
                       ref.yaw_acc_rad_s2, self._C, self._st)
            if r[0] != K.BAIL:
                self._r = r
                return _KERNEL_FLEW
            self._to_objects()
        return super()._own_step(t_us, est, ref)

    # ------------------------------------------------------------------ the stack's per-tick entry
    def step_wrench(self, t_us: int, est: StateEstimate, ref: FlatReference) -> tuple[float, float, float, float]:
        """:meth:`step` without building its message: ``(thrust, τx, τy, τz)`` as floats."""
        if not self._use_kernel:
            self._kernel_ticks(True)
        slow = self.slow_fix
        side: GpiController
        if slow is None:
            side = self
            out = self._own_step(t_us, est, ref)
        elif est.pos_meas_t_us == self._fix_t_us:
            # no new fix: the fix schedule's choice stands (it changes only with the gaps)
            side = slow if self._on_slow else self
            out = side._own_step(t_us, est, ref)
        else:
            out = self._fix_scheduled_step(slow, t_us, est, ref)
            side = slow if self._on_slow else self
        if out is _KERNEL_FLEW:
            r = side._r  # type: ignore[attr-defined]
            self._last = (side, out, ref)
            if slow is not None:  # (as the reference's step keeps it)
                self._last_thrust = r[0]
            return r
        self._last = (side, out, None)
        w = out.wrench
        if slow is not None:
            self._last_thrust = w.thrust_n
        tq = w.torque_frd_n_m
        return w.thrust_n, tq[0], tq[1], tq[2]

    def step(self, t_us: int, est: StateEstimate, ref: object) -> ControlOutput:
        """The reference's step (see the module docstring)."""
        if self._use_kernel:
            self._kernel_ticks(False)
        out = super().step(t_us, est, ref)
        self._last = (self, out, None)
        return out

    def _kernel_ticks(self, on: bool) -> None:
        """From now on the kernel flies (``step_wrench``) or the reference (``step``)."""
        for side in (self, self.slow_fix):
            if isinstance(side, EngagedGpi):
                side._to_objects()
                side._use_kernel = on

    def last_output(self) -> ControlOutput:
        """The last step's message: the reference's, or built from the kernel's result as the
        reference's ``_gpi_step`` builds it."""
        side, out, ref = self._last
        if out is not _KERNEL_FLEW:
            return out
        thrust, t0, t1, t2 = side._r
        v0, v1, v2, tau_psi, du, ddu, tau_th, tau_ph, e0, e1, e2, e_psi, governed, sat_u, code = (
            side._st[K.S_OUT:K.S_STATUS + 1].tolist())
        status, reason = ControlStatus.OK, ""
        if code == K.DEGRADED:
            status, reason = ControlStatus.DEGRADED, _SINGULAR
        elif code == K.SATURATED:
            status = ControlStatus.SATURATED
            reason = "gpi: " + ("thrust limit" if sat_u else "tilt limit") + " active, " + (
                "compensators frozen" if side.aw is AntiWindup.FREEZE else "anti-windup tracking")
        signals = (
            ("v_x", v0), ("v_y", v1), ("v_z", v2), ("v_psi", tau_psi),
            ("u_thrust_n", thrust), ("u_dot", du), ("u_ddot", ddu),
            ("tau_theta", tau_th), ("tau_phi", tau_ph),
            ("e_x_m", e0), ("e_y_m", e1), ("e_z_m", e2), ("e_psi_rad", e_psi),
            ("governor_active", governed),
        )
        return ControlOutput(wrench=WrenchCommand(thrust_n=thrust, torque_frd_n_m=(t0, t1, t2)),
                             status=status, reason=reason, target=ref, signals=signals)
