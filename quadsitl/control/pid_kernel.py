"""The PID's per-step arithmetic as one kernel: ``pid_step`` (the readable reference) and its
compiled form (``quadsitl.kernels``), both flying the same bits.

``pid.PidController`` holds the configuration and the bumpless engage; each control step it
calls ``pid_step(s, p, …)`` with the estimate and the reference as plain floats. ``s`` is the
controller's state (integrators, filters, caches) and ``p`` its constants, indexed by the
names below; the kernel reads ``p`` and updates ``s`` in place. With compiling on both are
float64 arrays, with ``QUADSITL_JIT=0`` Python lists (faster to index from Python).

The cascade, step by step, is described in ``pid.py``'s docstring; the sections below carry
the same numbers (1. position P … 5. rate PID).
"""

from __future__ import annotations

import math

# ---- state ``s`` (NaN marks "no previous sample" for T_PREV and TE_PREV)
(IVX, IVY, IVZ, BUMP_Z, IRX, IRY, IRZ, T_PREV, VPX, VPY, VPZ, AFX, AFY, AFZ, WPX, WPY, WPZ,
 DWX, DWY, DWZ, TE_PREV, ALPHA_DTE, ALPHA_ACC, ALPHA_RATE, FADE_DT, FADE_K, YAW_SP, YAW_CX,
 YAW_CY, ENGAGE_PENDING, ENGAGE_THRUST) = range(31)
N_STATE = 31

# ---- constants ``p``
(KP_XY, KP_Z, BRAKE_XY, SQRT_LIN_XY, SQRT_LIN_XY2, BRAKE_Z, SQRT_LIN_Z, VMAX_XY, VMAX_UP,
 VMAX_DOWN, ACC_D_HZ, RATE_D_HZ, KV_XY, KV_Z, KD_XY, KD_Z, MASS, G, IMAX_Z, BLEND_S, TMAX, TMIN,
 TAN_TILT, ARW_XY, EMAX, BAND, KI_XY, IMAX_XY, KI_Z, ATT_R, ATT_P, ATT_Y, YAW_W, RMAX_RP,
 RMAX_YAW, KR_RP, KR_YAW, KRD_RP, KRD_YAW, RIMAX_RP, KRI_RP, RIMAX_YAW, KRI_YAW,
 I00, I01, I02, I10, I11, I12, I20, I21, I22, DT, DT_LO, DT_HI) = range(55)
N_PARAM = 55

# ---- what the step reports besides the wrench (``status`` in the returned tuple)
OK, THRUST_LIMIT, TILT_LIMIT, NO_FIX = 0, 1, 2, 3


def derivative_lowpass(s, last: int, filt: int, x: float, y: float, z: float, a: float,
                       inv_dte: float) -> tuple[float, float, float]:
    """A fresh sample (x, y, z) differenced against the last one (``s[last:last+3]``) and
    low-passed into ``s[filt:filt+3]`` with gain ``a``; both updated in place, the filtered
    derivative returned: the velocity's (acceleration) and the gyro's (angular acceleration)
    derivative terms. Callable from the compiled kernel (``callable_from_kernels``)."""
    fx = s[filt] + a * ((x - s[last]) * inv_dte - s[filt])
    fy = s[filt + 1] + a * ((y - s[last + 1]) * inv_dte - s[filt + 1])
    fz = s[filt + 2] + a * ((z - s[last + 2]) * inv_dte - s[filt + 2])
    s[last], s[last + 1], s[last + 2] = x, y, z
    s[filt], s[filt + 1], s[filt + 2] = fx, fy, fz
    return fx, fy, fz


def pid_step(
    s, p, t_us: int,
    px: float, py: float, pz: float, vx: float, vy: float, vz: float,
    w: float, x: float, y: float, z: float, ox: float, oy: float, oz: float,
    te: int, position_valid: bool,
    rpx: float, rpy: float, rpz: float, rvx: float, rvy: float, rvz: float,
    rax: float, ray: float, raz: float, yaw_sp: float, yr: float, yaw_acc: float,
) -> tuple[float, float, float, float, float, float, float, float, float, float, int]:
    """One PID step. Returns ``(thrust, τx, τy, τz, v_sp n/e/d, a_sp n/e, tilt_sp, status)``."""
    # dt from the timestamps, clamped to a sane range around the nominal period
    tp = s[T_PREV]
    dt = p[DT] if tp != tp else (t_us - tp) * 1e-6
    if dt < p[DT_LO]:
        dt = p[DT_LO]
    elif dt > p[DT_HI]:
        dt = p[DT_HI]
    s[T_PREV] = t_us

    # ---- 1. position P → velocity setpoint (with feed-forward), limited
    kp, kpz = p[KP_XY], p[KP_Z]
    epx, epy, epz = rpx - px, rpy - py, rpz - pz
    en2 = epx * epx + epy * epy
    if en2 > p[SQRT_LIN_XY2]:
        en = math.sqrt(en2)
        k = math.sqrt(2.0 * p[BRAKE_XY] * (en - 0.5 * p[SQRT_LIN_XY])) / en
    else:
        k = kp
    vsx = k * epx + rvx
    vsy = k * epy + rvy
    lin_z = p[SQRT_LIN_Z]
    if epz > lin_z or epz < -lin_z:
        ez_abs = abs(epz)
        k = math.sqrt(2.0 * p[BRAKE_Z] * (ez_abs - 0.5 * lin_z)) / ez_abs
    else:
        k = kpz
    vsz = k * epz + rvz
    vmax = p[VMAX_XY]
    n2 = vsx * vsx + vsy * vsy
    if n2 > vmax * vmax:
        k = vmax / math.sqrt(n2)
        vsx *= k
        vsy *= k
    if vsz < -p[VMAX_UP]:
        vsz = -p[VMAX_UP]
    elif vsz > p[VMAX_DOWN]:
        vsz = p[VMAX_DOWN]

    # ---- 2. velocity PID → acceleration setpoint
    # Derivatives on measurement, over the estimate's own time step: the estimator may run
    # slower than the controller, and a repeated estimate is no new information.
    te_prev = s[TE_PREV]
    fax, fay, faz = s[AFX], s[AFY], s[AFZ]
    no_prev = te_prev != te_prev
    fresh = no_prev or te > te_prev
    inv_dte = 0.0
    if fresh:
        dte = dt if no_prev else (te - te_prev) * 1e-6
        s[TE_PREV] = te
        if dte != s[ALPHA_DTE]:
            s[ALPHA_DTE] = dte
            s[ALPHA_ACC] = 1.0 - math.exp(-2.0 * math.pi * p[ACC_D_HZ] * dte)
            s[ALPHA_RATE] = 1.0 - math.exp(-2.0 * math.pi * p[RATE_D_HZ] * dte)
        inv_dte = 1.0 / dte
        fax, fay, faz = derivative_lowpass(s, VPX, AFX, vx, vy, vz, s[ALPHA_ACC], inv_dte)
    evx, evy, evz = vsx - vx, vsy - vy, vsz - vz
    kvp, kvpz = p[KV_XY], p[KV_Z]
    asx = kvp * evx + s[IVX] - p[KD_XY] * fax + rax
    asy = kvp * evy + s[IVY] - p[KD_XY] * fay + ray
    asz = kvpz * evz - p[KD_Z] * faz + raz
    no_fix = not position_valid
    if no_fix:
        # No position fix for the estimator's timeout: the dead-reckoned horizontal state
        # drifts, so hold level (PX4's fallback to altitude mode); z stays on the baro.
        asx = asy = 0.0
    m, g = p[MASS], p[G]
    if s[ENGAGE_PENDING] != 0.0:
        # Bumpless: the first vertical force −T cos(tilt) = m (a_z − g) must be the
        # current one. The integrator takes the steady part (current thrust vs. weight,
        # as a thrust-model error would); the rest — what cancels the P term of a large
        # error at engage — goes into a term that fades out over engage_blend_s.
        s[ENGAGE_PENDING] = 0.0
        c22 = 1.0 - 2.0 * (x * x + y * y)
        target = g - s[ENGAGE_THRUST] * max(c22, 0.1) / m
        lim = p[IMAX_Z]
        iz = target - raz
        if abs(iz) > 0.3 * g:
            # Idle rotors on the ground (or a spool-up): the current thrust says nothing
            # about the model's error; leave the integrator empty.
            iz = 0.0
        s[IVZ] = lim if iz > lim else -lim if iz < -lim else iz
        s[BUMP_Z] = target - asz - s[IVZ]
    else:
        if dt != s[FADE_DT]:
            s[FADE_DT] = dt
            s[FADE_K] = math.exp(-dt / p[BLEND_S])
        s[BUMP_Z] *= s[FADE_K]
    asz += s[IVZ] + s[BUMP_Z]

    # ---- 3. thrust vector with vertical priority, tilt and thrust limits
    fz = m * (asz - g)  # NED: negative is up
    tmax, tmin = p[TMAX], p[TMIN]
    sat_z = 0
    if fz < -tmax:
        fz, sat_z = -tmax, -1  # wants more upward thrust than available
    elif fz > -tmin:
        fz, sat_z = -tmin, 1
    fx, fy = m * asx, m * asy
    fxy2 = fx * fx + fy * fy
    lim_xy = -fz * p[TAN_TILT]
    rem2 = tmax * tmax - fz * fz
    if rem2 < lim_xy * lim_xy:
        lim_xy = math.sqrt(rem2) if rem2 > 0.0 else 0.0
    sat_xy = fxy2 > lim_xy * lim_xy
    if sat_xy:
        k = lim_xy / math.sqrt(fxy2)
        fx *= k
        fy *= k
    # anti-windup: horizontal tracking ARW, vertical conditional integration
    if sat_xy:
        ex_aw = evx - p[ARW_XY] * (asx - fx / m)
        ey_aw = evy - p[ARW_XY] * (asy - fy / m)
    else:
        ex_aw, ey_aw = evx, evy
    emax = p[EMAX]
    ex_aw = emax if ex_aw > emax else -emax if ex_aw < -emax else ex_aw
    ey_aw = emax if ey_aw > emax else -emax if ey_aw < -emax else ey_aw
    # Integrate only what pushes toward the position reference: while braking into a
    # setpoint the velocity error opposes the position error and is a transient, not a
    # disturbance (a steady disturbance gives both the same sign).
    if ex_aw * epx < 0.0:
        ex_aw = 0.0
    if ey_aw * epy < 0.0:
        ey_aw = 0.0
    band2 = p[BAND] * p[BAND]
    if en2 > band2 or no_fix:
        ex_aw = ey_aw = 0.0
    ki, lim = p[KI_XY] * dt, p[IMAX_XY]
    ivx = s[IVX] + ki * ex_aw
    ivy = s[IVY] + ki * ey_aw
    s[IVX] = lim if ivx > lim else -lim if ivx < -lim else ivx
    s[IVY] = lim if ivy > lim else -lim if ivy < -lim else ivy
    if not ((sat_z < 0 and evz < 0.0) or (sat_z > 0 and evz > 0.0)):
        lim = p[IMAX_Z]
        ez_i = emax if evz > emax else -emax if evz < -emax else evz
        if ez_i * epz < 0.0 or epz * epz > band2:
            ez_i = 0.0
        ivz = s[IVZ] + p[KI_Z] * dt * ez_i
        s[IVZ] = lim if ivz > lim else -lim if ivz < -lim else ivz
    thrust = math.sqrt(fx * fx + fy * fy + fz * fz)
    inv = 1.0 / thrust
    bzx, bzy, bzz = -fx * inv, -fy * inv, -fz * inv  # desired body z (down) in NED

    # ---- 4. attitude: desired attitude from body z and yaw, PX4 reduced-attitude P
    if yaw_sp != s[YAW_SP]:
        s[YAW_SP] = yaw_sp
        s[YAW_CX] = -math.sin(yaw_sp)
        s[YAW_CY] = math.cos(yaw_sp)
    # Attitude whose body z is bz and whose heading is yaw_sp (PX4 bodyzToAttitude): body y
    # kept closest to the yaw direction's y axis (−sin yaw, cos yaw) in the plane ⟂ bz.
    ycx, ycy = s[YAW_CX], s[YAW_CY]
    bxx = ycy * bzz  # body x = y_C × body_z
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
    byx = bzy * bxz - bzz * bxy  # body y = body z × body x
    byy = bzz * bxx - bzx * bxz
    byz = bzx * bxy - bzy * bxx
    # R columns (bx, by, bz) → quaternion q_d (Shepperd)
    tr = bxx + byy + bzz
    if tr > 0.0:
        k = 0.5 / math.sqrt(tr + 1.0)
        qdw, qdx, qdy, qdz = 0.25 / k, (byz - bzy) * k, (bzx - bxz) * k, (bxy - byx) * k
    elif bxx > byy and bxx > bzz:
        k = 2.0 * math.sqrt(1.0 + bxx - byy - bzz)
        qdw, qdx, qdy, qdz = (byz - bzy) / k, 0.25 * k, (byx + bxy) / k, (bzx + bxz) / k
    elif byy > bzz:
        k = 2.0 * math.sqrt(1.0 + byy - bxx - bzz)
        qdw, qdx, qdy, qdz = (bzx - bxz) / k, (byx + bxy) / k, 0.25 * k, (bzy + byz) / k
    else:
        k = 2.0 * math.sqrt(1.0 + bzz - bxx - byy)
        qdw, qdx, qdy, qdz = (bxy - byx) / k, (bzx + bxz) / k, (bzy + byz) / k, 0.25 * k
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
        mw = qrw * qdw + qrx * qdx + qry * qdy + qrz * qdz
        mz = qrw * qdz - qrz * qdw - qrx * qdy + qry * qdx
        if mw < 0.0:
            mw, mz = -mw, -mz
        mw = 1.0 if mw > 1.0 else mw
        mz = 1.0 if mz > 1.0 else -1.0 if mz < -1.0 else mz
        yw = p[YAW_W]
        c = math.cos(yw * math.acos(mw))
        sn = math.sin(yw * math.asin(mz))
        # q_d ← q_red ⊗ (c, 0, 0, s)
        dw = qrw * c - qrz * sn
        dx = qrx * c + qry * sn
        dy = qry * c - qrx * sn
        dz = qrz * c + qrw * sn
    else:
        dw, dx, dy, dz = qdw, qdx, qdy, qdz  # ~180° away: PX4 falls back to the full attitude
    # attitude error in body: q_e = q⁻¹ ⊗ q_d, e = 2 sign(w) vec
    ew = w * dw + x * dx + y * dy + z * dz
    ex = w * dx - x * dw - y * dz + z * dy
    ey = w * dy + x * dz - y * dw - z * dx
    ez = w * dz - x * dy + y * dx - z * dw
    k2 = 2.0 if ew >= 0.0 else -2.0
    wsx = p[ATT_R] * k2 * ex
    wsy = p[ATT_P] * k2 * ey
    wsz = p[ATT_Y] * k2 * ez
    # yaw-rate feed-forward: world z rate seen in the body (third row of R)
    if yr != 0.0:
        wsx += 2.0 * (x * z - w * y) * yr
        wsy += 2.0 * (y * z + w * x) * yr
        wsz += (1.0 - 2.0 * (x * x + y * y)) * yr
    rmax, ymax = p[RMAX_RP], p[RMAX_YAW]
    wsx = rmax if wsx > rmax else -rmax if wsx < -rmax else wsx
    wsy = rmax if wsy > rmax else -rmax if wsy < -rmax else wsy
    wsz = ymax if wsz > ymax else -ymax if wsz < -ymax else wsz

    # ---- 5. rate PID → angular acceleration → torque
    dwx, dwy, dwz = s[DWX], s[DWY], s[DWZ]
    if fresh:
        dwx, dwy, dwz = derivative_lowpass(s, WPX, DWX, ox, oy, oz, s[ALPHA_RATE], inv_dte)
    erx, ery, erz = wsx - ox, wsy - oy, wsz - oz
    krp, kry = p[KR_RP], p[KR_YAW]
    alx = krp * erx + s[IRX] - p[KRD_RP] * dwx
    aly = krp * ery + s[IRY] - p[KRD_RP] * dwy
    alz = kry * erz + s[IRZ] - p[KRD_YAW] * dwz + yaw_acc
    lim = p[RIMAX_RP]
    k = p[KRI_RP] * dt
    irx = s[IRX] + k * erx
    iry = s[IRY] + k * ery
    s[IRX] = lim if irx > lim else -lim if irx < -lim else irx
    s[IRY] = lim if iry > lim else -lim if iry < -lim else iry
    lim = p[RIMAX_YAW]
    irz = s[IRZ] + p[KRI_YAW] * dt * erz
    s[IRZ] = lim if irz > lim else -lim if irz < -lim else irz
    # τ = I α + ω × I ω
    i00, i01, i02 = p[I00], p[I01], p[I02]
    i10, i11, i12 = p[I10], p[I11], p[I12]
    i20, i21, i22 = p[I20], p[I21], p[I22]
    hx = i00 * ox + i01 * oy + i02 * oz
    hy = i10 * ox + i11 * oy + i12 * oz
    hz = i20 * ox + i21 * oy + i22 * oz
    tqx = i00 * alx + i01 * aly + i02 * alz + (oy * hz - oz * hy)
    tqy = i10 * alx + i11 * aly + i12 * alz + (oz * hx - ox * hz)
    tqz = i20 * alx + i21 * aly + i22 * alz + (ox * hy - oy * hx)

    status = NO_FIX if no_fix else THRUST_LIMIT if sat_z != 0 else TILT_LIMIT if sat_xy else OK
    return (thrust, tqx, tqy, tqz, vsx, vsy, vsz, fx / m, fy / m,
            math.acos(bzz if bzz < 1.0 else 1.0), status)
