"""GPI's engaged step as one kernel, ``gpi_step``, and its compiled form (``quadsitl.kernels``).

The readable controller (``controller.py`` with ``flatness.py``, ``compensators.py``,
``governor.py``) is the reference: ``gpi_step`` is its ``_gpi_step`` for the common tick, the
same arithmetic in the same order on plain floats, with the controller's state in one float64
array (``st``, slots below) and its constants in three (``C``; the compensators' δ-form
matrices ``K``, one row per axis; the injected loop's gains ``KI``). ``engaged.py`` moves the
state between the controller's objects and the array, and calls the kernel.

The rare ticks stay the reference's: where the step would anchor the governor (engagement,
a jump in y*, an error beyond ``reanchor_error_m``, the lift-off of ``lift_off_m``) or shift
it (a change of the feedback's source), the kernel returns ``BAIL`` *before changing
anything* and the Python step flies that tick, from the same state: the same bits either way
(tests fly both). The spool-up on the ground is the reference's too.

numba's disk cache checks only this file for changes, not its callees' (``flatness``,
``firmware_sim.rotations``): after editing one of those, touch this file (or delete its
``__pycache__/*.nbi``), or the old compiled code loads. The compiled-vs-Python tests fail
when that happens.
"""

from __future__ import annotations

import math

from firmware_sim.rotations import quat_rotate, quat_to_euler, wrap_pi
from quadsitl.control.gpi.flatness import b_yaw_frame, body_acc_from_euler, body_torque, euler_rates, invert, n_and_b, tilt_axis
from quadsitl.kernels import callable_from_kernels

MAX_FIX_AGE_S = 0.2  # the reference is taken at most this far back (controller._lag)
NMAX = 8  # compensator states per axis, at most (3 + rolloff ≤ 6)

# ---- constants ``C``
(C_DT, C_MASS, C_G, C_UMIN, C_UMAX, C_TILT, C_CGUARD, C_KB1, C_KB2, C_KRATE, C_BAND, C_REANCHOR_ON,
 C_REANCHOR, C_HOLDOFF_US, C_TAU_M, C_ACC_ON, C_ACC_ALPHA, C_FILTERED, C_STALE_ON, C_STALE_US,
 C_DRAG, _C1, _C2, C_J, *_CJ) = range(32)
(C_INJECTED, C_AW, C_TQ_LEAD, C_ALIGN, C_JUMP_ON, C_JUMP_V, C_JUMP_A, C_JUMP_P_ON, C_JUMP_P) = range(32, 41)
AW_OBSERVER, AW_FREEZE, AW_NONE = 0.0, 1.0, 2.0  # C[C_AW]: config.AntiWindup
# the compensators, one row of K_COLS per axis x, y, z, ψ from C_K (the injected loop: only
# ψ's, and the states' lengths); columns:
K_N, K_D = 0, 1  # the state's length, D
K_B = 2  # B (NMAX), then C (NMAX), the anti-windup gain L (NMAX), A row by row (NMAX²)
K_C = K_B + NMAX
K_L = K_C + NMAX
K_A = K_L + NMAX
K_COLS = K_A + NMAX * NMAX
C_K = 41
C_KI = C_K + 4 * K_COLS  # the injected loop's gains k₋₁ … k₃, 5 per axis x, y, z
N_CONST = C_KI + 15

# ---- state ``st`` (*_OK: 1.0 where the controller's attribute is not None)
S_U, S_DU, S_WREF = 0, 1, 2  # u, u̇, ω_ref (3)
S_ON_FUSED, S_EMEAS_OK, S_EMEAS = 5, 6, 7  # the feedback's source, its last error (3)
S_HOLD_OK, S_HOLD_Z, S_T_ANCHOR = 10, 11, 12  # _ground_hold_z, _t_anchor_us
S_VPREV_OK, S_VPREV, S_ACC_OK, S_ACC = 13, 14, 17, 18  # _track_acc's: last velocity, acceleration
S_LTQ_OK, S_LTQ = 21, 22  # the last torque (torque_lag_lead)
S_GOV_OK, S_GOV = 25, 26  # the governor's δ: 8 per NED axis
S_PREV_OK, S_PREV = 50, 51  # the governor's last reference: t, pos, vel, acc, jerk (13)
S_PHI_S, S_PHI_F, S_A_S, S_A_F = 64, 80, 96, 100  # its Φ (slow, fast; row by row) and (s + ω)⁴'s a
S_XC = 104  # the compensator states, NMAX per axis x, y, z, ψ
# the step's logged signals (written by each step the kernel flies): v (3), τψ, u̇, ü, τθ, τφ,
# e (3), e_ψ, governed, sat_u; then its status
S_OUT = S_XC + 4 * NMAX
N_OUT = 14
S_STATUS = S_OUT + N_OUT
S_SCRATCH = S_STATUS + 1  # NMAX slots: a compensator's states before its advance
N_STATE = S_SCRATCH + NMAX

OK, DEGRADED, SATURATED = 0.0, 1.0, 2.0  # st[S_STATUS]
BAIL = -1.0  # the thrust ``gpi_step`` returns when it leaves the tick to the Python step


def _max(a, b):
    """Python's ``max(a, b)`` (the first unless the second is greater), NaN included."""
    return b if b > a else a


def _min(a, b):
    return b if b < a else a


def _comp_output(C, i, st, e):
    """v = C x + D e of axis ``i`` (compensators.compensator_kernels' ``output``: the sum from
    0.0, left to right)."""
    o = S_XC + NMAX * i
    acc = 0.0
    for j in range(int(C[C_K + K_COLS * i + K_N])):
        acc += C[C_K + K_COLS * i + K_C + j] * st[o + j]
    return acc + C[C_K + K_COLS * i + K_D] * e


def _comp_advance(C, i, st, e, dt):
    """x⁺ = x + T (A x + B e) of axis ``i``'s states in ``st`` (``advance``)."""
    o, x = S_XC + NMAX * i, S_SCRATCH
    n = int(C[C_K + K_COLS * i + K_N])
    for j in range(n):
        st[x + j] = st[o + j]
    for r in range(n):
        acc = 0.0
        for j in range(n):
            acc += C[C_K + K_COLS * i + K_A + NMAX * r + j] * st[x + j]
        st[o + r] = st[x + r] + dt * (acc + C[C_K + K_COLS * i + K_B + r] * e)


def _injected_axis(C, i, st, ff, e, ev, ea, ej):
    """Υ of axis ``i`` in the injected loop (``CompensatorBank.injected_snap``)."""
    k = C_KI + 5 * i
    return ff - (C[k] * st[S_XC + NMAX * i] + C[k + 1] * e + C[k + 2] * ev + C[k + 3] * ea + C[k + 4] * ej)


def _governor_axis(st, i):
    """δ of NED axis ``i`` at this tick, (δ, δ̇, δ̈, δ⃛, δ⁽⁴⁾), and its advance by one period in
    ``st`` (``ReferenceGovernor.governed`` and ``_advance``); second: the advanced states' max |·|."""
    o = S_GOV + 8 * i
    g0, g1, g2, g3, g4, g5, g6, g7 = st[o], st[o + 1], st[o + 2], st[o + 3], st[o + 4], st[o + 5], st[o + 6], st[o + 7]
    a, b = S_A_S, S_A_F
    d = (g0 + g4, g1 + g5, g2 + g6, g3 + g7,
         -(st[a] * g0 + st[a + 1] * g1 + st[a + 2] * g2 + st[a + 3] * g3
           + st[b] * g4 + st[b + 1] * g5 + st[b + 2] * g6 + st[b + 3] * g7))
    big = 0.0
    for r in range(4):
        ps, pf = S_PHI_S + 4 * r, S_PHI_F + 4 * r
        st[o + r] = st[ps] * g0 + st[ps + 1] * g1 + st[ps + 2] * g2 + st[ps + 3] * g3
        st[o + 4 + r] = st[pf] * g4 + st[pf + 1] * g5 + st[pf + 2] * g6 + st[pf + 3] * g7
    for j in range(8):
        big = _max(big, abs(st[o + j]))
    return d, big


def _tilt_barrier(C, tau, angle, rate):
    """The Euler acceleration ``tau`` braked by the tilt barrier of ``angle`` (and whether it was)."""
    lim, kb1, kb2 = C[C_TILT], C[C_KB1], C[C_KB2]
    hi = kb1 * (lim - angle) - kb2 * rate
    lo = -kb1 * (lim + angle) - kb2 * rate
    if tau > hi:
        return hi, True
    if tau < lo:
        return lo, True
    return tau, False


def _model_acc_jerk_ned(C, q, rate, u, du, vel):
    """``GpiController._model_acc_jerk_ned``."""
    p, qr = rate[0], rate[1]
    um = u / C[C_MASS]
    f = quat_rotate(q, (0.0, 0.0, -um))
    jk = quat_rotate(q, (-um * qr, um * p, -du / C[C_MASS]))
    acc = (f[0], f[1], f[2] + C[C_G])
    if C[C_INJECTED] > 0.5:
        k0, k1, k2 = C[C_DRAG], C[C_DRAG + 1], C[C_DRAG + 2]
        acc = (acc[0] - k0 * vel[0], acc[1] - k1 * vel[1], acc[2] - k2 * vel[2])
        jk = (jk[0] - k0 * acc[0], jk[1] - k1 * acc[1], jk[2] - k2 * acc[2])
    return acc, jk


def gpi_step(t_us, est_t_us, fix_t_us, px, py, pz, mx, my, mz, vx, vy, vz, qw, qx, qy, qz, wx, wy, wz, heading,
             rpx, rpy, rpz, rvx, rvy, rvz, rax, ray, raz, rjx, rjy, rjz, rsx, rsy, rsz, yaw, yaw_rate, yaw_acc, C, st):
    """One engaged GPI step (``GpiController._gpi_step``, no anchor pending), on the estimate
    (fused position, the fix, velocity, attitude, rate, heading) and the reference as floats
    (plain floats cross into a compiled call cheaper than tuples). Updates ``st`` (the logged
    signals at ``S_OUT``, the status at ``S_STATUS``); returns (thrust, τ (3)) as the stack
    takes them, or (``BAIL``, …) with ``st`` untouched where the reference's step anchors or
    shifts the governor (a thrust the step never commands: it is at least ``u_min`` > 0)."""
    bail = (BAIL, 0.0, 0.0, 0.0)
    pos_ned, pos_meas, vel, q, rate = (px, py, pz), (mx, my, mz), (vx, vy, vz), (qw, qx, qy, qz), (wx, wy, wz)
    rp, rv, ra, rj, rs = (rpx, rpy, rpz), (rvx, rvy, rvz), (rax, ray, raz), (rjx, rjy, rjz), (rsx, rsy, rsz)
    dt = C[C_DT]
    # _track_acc, kept in locals until the bail checks are passed
    track = C[C_ACC_ON] > 0.5
    acc_ok = st[S_ACC_OK] > 0.5
    ae0, ae1, ae2 = st[S_ACC], st[S_ACC + 1], st[S_ACC + 2]
    if track and st[S_VPREV_OK] > 0.5:
        if not acc_ok:
            ae0, ae1, ae2 = 0.0, 0.0, 0.0
        k, f = C[C_ACC_ALPHA], 1.0 / dt
        ae0 = ae0 + k * ((vel[0] - st[S_VPREV]) * f - ae0)
        ae1 = ae1 + k * ((vel[1] - st[S_VPREV + 1]) * f - ae1)
        ae2 = ae2 + k * ((vel[2] - st[S_VPREV + 2]) * f - ae2)
        acc_ok = True
    # ---- feedback (NED/FRD → P)
    roll, pitch_n, yaw_n = quat_to_euler(q)
    p_r, q_r, r_r = rate[0], rate[1], rate[2]
    droll, dpitch_n, dyaw_n, g_pitch = euler_rates(roll, pitch_n, p_r, q_r, r_r, C[C_CGUARD])
    ph, th, psi = roll, -pitch_n, -yaw_n
    dph, dth, dpsi = droll, -dpitch_n, -dyaw_n
    fused = C[C_FILTERED] > 0.5 or (C[C_STALE_ON] > 0.5 and t_us - fix_t_us > C[C_STALE_US])
    if fused:
        pm, t_meas = pos_ned, est_t_us
    else:
        pm, t_meas = pos_meas, fix_t_us
    lag = 0.0
    if C[C_ALIGN] > 0.5:
        lag = _min(_max((t_us - t_meas) * 1e-6, 0.0), MAX_FIX_AGE_S)
    em0 = pm[0] - (rp[0] - lag * rv[0])
    em1 = pm[1] - (rp[1] - lag * rv[1])
    em2 = pm[2] - (rp[2] - lag * rv[2])
    if fused != (st[S_ON_FUSED] > 0.5):
        return bail  # the source changes: the governor shifts (_switch_source)
    if st[S_HOLD_OK] > 0.5 and pos_ned[2] < st[S_HOLD_Z]:
        return bail  # lifted off: anchors
    # the governor's jump check (ReferenceGovernor.jumped)
    if st[S_PREV_OK] > 0.5 and C[C_JUMP_ON] > 0.5:
        pv = st[S_PREV:S_PREV + 13]
        dtj = (t_us - pv[0]) * 1e-6
        jv, ja = C[C_JUMP_V], C[C_JUMP_A]
        jp = C[C_JUMP_P] if C[C_JUMP_P_ON] > 0.5 else math.inf
        for i in range(3):
            p_1, v_1, a_1, j_1 = pv[1 + i], pv[4 + i], pv[7 + i], pv[10 + i]  # the last tick's
            if (abs(rv[i] - v_1 - dtj * 0.5 * (a_1 + ra[i])) > jv or abs(ra[i] - a_1 - dtj * j_1) > ja
                    or abs(rp[i] - p_1 - dtj * 0.5 * (v_1 + rv[i])) > jp):
                return bail  # a step in y*: anchors
    gov_on = st[S_GOV_OK] > 0.5
    if C[C_REANCHOR_ON] > 0.5 and t_us - st[S_T_ANCHOR] >= C[C_HOLDOFF_US]:
        slack = C[C_REANCHOR] + (abs(rv[0]) + abs(rv[1]) + abs(rv[2])) * lag
        far = 0.0
        for i in range(3):
            d0 = st[S_GOV + 8 * i] + st[S_GOV + 8 * i + 4] if gov_on else 0.0
            x = abs(pm[i] - rp[i] - d0)
            if i == 0 or x > far:  # Python's max(): the first, replaced only by a greater one
                far = x
        if far > slack:
            return bail  # far from the governed reference: anchors
    # ---- from here on the step commits: the bookkeeping of the checks above
    if track:
        st[S_VPREV_OK], st[S_VPREV], st[S_VPREV + 1], st[S_VPREV + 2] = 1.0, vel[0], vel[1], vel[2]
        if acc_ok:
            st[S_ACC_OK], st[S_ACC], st[S_ACC + 1], st[S_ACC + 2] = 1.0, ae0, ae1, ae2
    st[S_EMEAS_OK], st[S_EMEAS], st[S_EMEAS + 1], st[S_EMEAS + 2] = 1.0, em0, em1, em2
    st[S_PREV_OK], st[S_PREV] = 1.0, t_us
    for i in range(3):
        st[S_PREV + 1 + i], st[S_PREV + 4 + i], st[S_PREV + 7 + i], st[S_PREV + 10 + i] = rp[i], rv[i], ra[i], rj[i]
    # ---- the governed reference y* + δ, then δ advanced (ReferenceGovernor.governed)
    pr0, pr1, pr2, vr0, vr1, vr2, ar0, ar1, ar2 = rp[0], rp[1], rp[2], rv[0], rv[1], rv[2], ra[0], ra[1], ra[2]
    jr0, jr1, jr2, sr0, sr1, sr2 = rj[0], rj[1], rj[2], rs[0], rs[1], rs[2]
    if gov_on:
        d0, big0 = _governor_axis(st, 0)
        d1, big1 = _governor_axis(st, 1)
        d2, big2 = _governor_axis(st, 2)
        pr0, pr1, pr2 = pr0 + d0[0], pr1 + d1[0], pr2 + d2[0]
        vr0, vr1, vr2 = vr0 + d0[1], vr1 + d1[1], vr2 + d2[1]
        ar0, ar1, ar2 = ar0 + d0[2], ar1 + d1[2], ar2 + d2[2]
        jr0, jr1, jr2 = jr0 + d0[3], jr1 + d1[3], jr2 + d2[3]
        sr0, sr1, sr2 = sr0 + d0[4], sr1 + d1[4], sr2 + d2[4]
        if _max(_max(big0, big1), big2) < 1e-9:  # spent (ReferenceGovernor._advance)
            st[S_GOV_OK] = 0.0
            for j in range(24):
                st[S_GOV + j] = 0.0
    # ---- errors e = y − y* in P, at the fix's instant
    l1, l2, l3, l4 = -lag, lag * lag / 2.0, -math.pow(lag, 3.0) / 6.0, math.pow(lag, 4.0) / 24.0
    e0 = pm[0] - (pr0 + l1 * vr0 + l2 * ar0 + l3 * jr0 + l4 * sr0)
    e1 = -(pm[1] - (pr1 + l1 * vr1 + l2 * ar1 + l3 * jr1 + l4 * sr1))
    e2 = -(pm[2] - (pr2 + l1 * vr2 + l2 * ar2 + l3 * jr2 + l4 * sr2))
    yaw_ref_at_fix = yaw - yaw_rate * lag + yaw_acc * lag * lag / 2.0
    e_psi = -wrap_pi(heading - yaw_ref_at_fix)
    kd0, kd1, kd2 = C[C_DRAG], C[C_DRAG + 1], C[C_DRAG + 2]
    sp0, sp1, sp2 = sr0 + kd0 * jr0, -(sr1 + kd1 * jr1), -(sr2 + kd2 * jr2)
    ddpsi_ref_p = -yaw_acc
    # ---- compensators, v = ff − (C x + D e) (CompensatorBank.snap / injected_snap / yaw)
    u0, du0 = st[S_U], st[S_DU]
    injected = C[C_INJECTED] > 0.5
    hold = st[S_HOLD_OK] > 0.5
    if injected:
        acc, jk = _model_acc_jerk_ned(C, q, rate, u0, du0, vel)
        h = lag * lag / 2.0
        ev = (vel[0] - (vr0 - lag * ar0 + h * jr0), -(vel[1] - (vr1 - lag * ar1 + h * jr1)),
              -(vel[2] - (vr2 - lag * ar2 + h * jr2)))
        ea = (acc[0] - ar0, -(acc[1] - ar1), -(acc[2] - ar2))
        ej = (jk[0] - jr0, -(jk[1] - jr1), -(jk[2] - jr2))
        ff = (sr0 + kd0 * jk[0], -(sr1 + kd1 * jk[1]), -(sr2 + kd2 * jk[2]))
        v0 = _injected_axis(C, 0, st, ff[0], e0, ev[0], ea[0], ej[0])
        v1 = _injected_axis(C, 1, st, ff[1], e1, ev[1], ea[1], ej[1])
        v2 = _injected_axis(C, 2, st, ff[2], e2, ev[2], ea[2], ej[2])
        if hold:
            v0, v1 = sp0, sp1
    else:
        v0, v1, v2 = sp0 - _comp_output(C, 0, st, e0), sp1 - _comp_output(C, 1, st, e1), sp2 - _comp_output(C, 2, st, e2)
    tau_psi = ddpsi_ref_p - _comp_output(C, 3, st, e_psi)
    # ---- input transformation (eq. 35)
    cg = C[C_CGUARD]
    ddu, tau_th, tau_ph, g_n = invert(C[C_MASS], u0, du0, th, ph, psi, dth, dph, dpsi, tau_psi,
                                      (v0, v1, v2), C[C_UMIN], cg * cg)
    # ---- limits
    tau_th, sat_th = _tilt_barrier(C, tau_th, th, dth)
    tau_ph, sat_ph = _tilt_barrier(C, tau_ph, ph, dph)
    sat_xy = sat_th or sat_ph
    u1 = u0 + dt * du0 + 0.5 * dt * dt * ddu
    du1 = du0 + dt * ddu
    thrust = u0 + 0.5 * dt * du0 + dt * dt * ddu / 6.0
    thrust += C[C_TAU_M] * (du0 + 0.5 * dt * ddu)
    sat_u = False
    umax, umin = C[C_UMAX], C[C_UMIN]
    if u1 > umax:
        u1, du1, sat_u = umax, _min(du1, 0.0), True
    elif u1 < umin:
        u1, du1, sat_u = umin, _max(du1, 0.0), True
    if thrust > umax:
        thrust, sat_u = umax, True
    elif thrust < umin:
        thrust, sat_u = umin, True
    st[S_U], st[S_DU] = u1, du1
    # ---- compensator state update (CompensatorBank.update)
    if injected:
        for i in range(3):
            if not (sat_u or (i < 2 and (sat_xy or hold))):
                st[S_XC + NMAX * i] = st[S_XC + NMAX * i] + dt * (e0 if i == 0 else e1 if i == 1 else e2)
    elif (sat_u or sat_xy) and C[C_AW] == AW_OBSERVER:
        ddu_app = (du1 - du0) / dt if sat_u else ddu
        nm, bm = n_and_b(C[C_MASS], _max(u0, umin), du0, th, ph, psi, dth, dph, dpsi, tau_psi)
        sp, v = (sp0, sp1, sp2), (v0, v1, v2)
        for i in range(3):
            ups = nm[i][0] * ddu_app + nm[i][1] * tau_th + nm[i][2] * tau_ph + bm[i]
            corr = (sp[i] - ups) - (sp[i] - v[i])
            _comp_advance(C, i, st, e0 if i == 0 else e1 if i == 1 else e2, dt)
            for j in range(int(C[C_K + K_COLS * i + K_N])):
                st[S_XC + NMAX * i + j] = st[S_XC + NMAX * i + j] + dt * C[C_K + K_COLS * i + K_L + j] * corr
    else:
        for i in range(3):
            if C[C_AW] == AW_FREEZE and (sat_u or (sat_xy and i < 2)):
                continue
            _comp_advance(C, i, st, e0 if i == 0 else e1 if i == 1 else e2, dt)
    _comp_advance(C, 3, st, e_psi, dt)
    # ---- rotational realisation (FRD)
    wd = body_acc_from_euler(roll, pitch_n, droll, dpitch_n, dyaw_n, tau_ph, -tau_th, -tau_psi)
    k = C[C_KRATE]
    if k > 0.0:
        wr0, wr1, wr2 = st[S_WREF], st[S_WREF + 1], st[S_WREF + 2]
        cmd = (wd[0] + k * (wr0 - p_r), wd[1] + k * (wr1 - q_r), wd[2] + k * (wr2 - r_r))
        band = C[C_BAND]
        st[S_WREF] = _min(_max(wr0 + dt * wd[0], p_r - band), p_r + band)
        st[S_WREF + 1] = _min(_max(wr1 + dt * wd[1], q_r - band), q_r + band)
        st[S_WREF + 2] = _min(_max(wr2 + dt * wd[2], r_r - band), r_r + band)
    else:
        cmd = wd
    J = ((C[C_J], C[C_J + 1], C[C_J + 2]), (C[C_J + 3], C[C_J + 4], C[C_J + 5]), (C[C_J + 6], C[C_J + 7], C[C_J + 8]))
    torque = body_torque(J, cmd, (p_r, q_r, r_r))
    if C[C_TAU_M] > 0.0 and C[C_TQ_LEAD] > 0.5:
        had = st[S_LTQ_OK] > 0.5
        tp0, tp1, tp2 = st[S_LTQ], st[S_LTQ + 1], st[S_LTQ + 2]
        st[S_LTQ_OK], st[S_LTQ], st[S_LTQ + 1], st[S_LTQ + 2] = 1.0, torque[0], torque[1], torque[2]
        if had:
            k = C[C_TAU_M] / dt
            torque = (torque[0] + k * (torque[0] - tp0), torque[1] + k * (torque[1] - tp1),
                      torque[2] + k * (torque[2] - tp2))
    status = OK
    if g_n or g_pitch:
        status = DEGRADED
    elif sat_u or sat_xy:
        status = SATURATED
    o = S_OUT
    st[o], st[o + 1], st[o + 2], st[o + 3], st[o + 4], st[o + 5], st[o + 6] = v0, v1, v2, tau_psi, du1, ddu, tau_th
    st[o + 7], st[o + 8], st[o + 9], st[o + 10], st[o + 11] = tau_ph, e0, e1, e2, e_psi
    st[o + 12], st[o + 13], st[S_STATUS] = 1.0 if gov_on else 0.0, 1.0 if sat_u else 0.0, status
    return (thrust, torque[0], torque[1], torque[2])


def register() -> None:
    """Let the compiled ``gpi_step`` call its helpers (no effect with compiling off)."""
    callable_from_kernels(quat_rotate, quat_to_euler, wrap_pi, tilt_axis, b_yaw_frame, n_and_b, invert, euler_rates,
                          body_acc_from_euler, body_torque, _max, _min, _comp_output, _comp_advance, _injected_axis, _tilt_barrier,
                          _governor_axis, _model_acc_jerk_ned)
