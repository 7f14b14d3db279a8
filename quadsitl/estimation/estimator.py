"""The state estimator: Mahony attitude + a per-axis position/velocity Kalman filter.

Frames and units: NED world, FRD body, SI units, integer µs timestamps.

- Attitude (``attitude.MahonyFilter``): gyro integration, accelerometer tilt correction,
  magnetometer heading correction, gyro-bias estimate.
- Position/velocity (``position_kf.PositionKf``): three [p, v, b] filters propagated with the
  accelerometer rotated to NED plus gravity; corrected by position fixes (GPS with velocity,
  motion capture position only; with the 1-σ each sample claims) and barometric altitude.

Time: every step's ``dt`` comes from the samples' own ``t_us`` (clamped; duplicates and
out-of-order samples are skipped, never integrated backwards). The filter lives at the time of
the newest IMU sample. Delayed measurements (position fix, baro, mag: their ``t_us`` is the
time of *measurement*, delivered after the sensor latency) are compared with the state the
filter had at that time — a short history of the propagated state, plus the corrections
applied since (``history.StateHistory``) — and the resulting correction is carried forward to
the present through the transition matrix. This is exact for the linear position model, up to
using the current covariance for the gain.

IMU downsampling (as PX4's EKF2): ``on_imu`` only checks a sample and adds its delta angle
and delta velocity to running sums; attitude and position are propagated over the summed
interval (mean rate and specific force, the latter carried to the body frame each step pairs
it with) once ``imu_batch_s`` has accumulated, and on demand before any fusion or published
estimate — so whatever reads or corrects the filter sees it at the newest sample. The
history used for latency compensation then holds one entry per propagation, with the
acceleration and yaw rate to extrapolate between entries. ``imu_batch_s = 0`` propagates on
every sample (the reference the tests compare the batched filter with).

Standing still on GPS (its velocity under 0.2 m/s for 0.2 s), an attitude 10° or more off the
accelerometer's tilt is re-levelled on it (``Estimator._releveling``): an error the gyro
never saw, such as a tilted touchdown the ground levels, is otherwise never levelled (a_kin
follows the velocity the tilt drags off).

Non-finite samples are refused and counted; dropouts only make the estimate coast (and
``position_valid``/``attitude_valid`` turn false after their timeouts); nothing turns NaN.
Hot path (``on_imu``, ``estimate``) in plain floats. The arithmetic of the propagation, the
published estimate and the corrections is in kernels (``propagation.py``,
``position_kf.correct`` / ``propagate_covariance``, ``attitude.correct_heading``), compiled
at construction (``quadsitl.kernels``), on one state vector the attitude and position
filters share.
"""

from __future__ import annotations

import math

import numpy as np

from firmware_sim.bus import BaroSample, ImuSample, MagSample, PositionFixSample
from firmware_sim.rotations import Vec3
from qsconfig.positional import positional_builder
from quadsitl.estimation import propagation as P
from quadsitl.estimation.attitude import MahonyFilter, correct_heading
from quadsitl.estimation.config import EstimatorConfig
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.estimation.history import StateHistory
from quadsitl.estimation.position_kf import PositionKf, correct, correct_axes, propagate_covariance
from quadsitl.kernels import callable_from_kernels, compiled, jit_enabled

__all__ = ["Estimator", "EstimatorConfig"]

_TWO_PI = 2.0 * math.pi
_state_estimate = positional_builder(StateEstimate)


class Estimator:
    """See the module docstring. One instance per vehicle; samples in, ``estimate`` out."""

    def __init__(
        self,
        cfg: EstimatorConfig = EstimatorConfig(),
        initial_pos_ned_m: Vec3 = (0.0, 0.0, 0.0),
        initial_yaw_rad: float = 0.0,
    ) -> None:
        self.cfg = cfg
        self._g = g = cfg.gravity_m_s2
        # The state the kernels propagate (attitude, position means, what is carried between
        # propagations): a float64 array for the compiled kernels, a list for the Python ones.
        jit = jit_enabled()
        self._s = state = np.zeros(P.N_STATE) if jit else [0.0] * P.N_STATE
        consts = [0.0] * P.N_CONST
        for i, v in ((P.G, g), (P.ACC_GATE, cfg.acc_gate_m_s2), (P.BIAS_MAX, cfg.gyro_bias_max_rad_s),
                     (P.KP, cfg.att_kp), (P.KI, cfg.att_ki), (P.KP_ALIGN, cfg.att_kp * cfg.align_gain),
                     (P.ACC_LPF, 1.0 / cfg.acc_kin_tau_s),
                     # at rest: |f| within 5 % of g (and a small rate)
                     (P.REST_LO2, (0.95 * g) ** 2), (P.REST_HI2, (1.05 * g) ** 2),
                     (P.QA, cfg.accel_noise_m_s2**2), (P.QB, cfg.accel_bias_noise**2),
                     (P.GATE2, cfg.innovation_gate_sigma * cfg.innovation_gate_sigma),
                     (P.ACC_BIAS_MAX, cfg.accel_bias_max_m_s2)):
            consts[i] = float(v)
        self._c = np.array(consts) if jit else consts
        self.att = MahonyFilter(state, gravity_m_s2=cfg.gravity_m_s2)
        self.att.align((0.0, 0.0, -cfg.gravity_m_s2), initial_yaw_rad)
        self.kf = PositionKf(initial_pos_ned_m, state, pos_std_m=cfg.init_pos_std_m,
                             vel_std_m_s=cfg.init_vel_std_m_s, bias_std_m_s2=cfg.init_bias_std_m_s2)
        self._initial_pos = tuple(float(v) for v in initial_pos_ned_m)
        self._yaw0 = float(initial_yaw_rad)
        self._dt_max = cfg.imu_dt_max_s
        self._dt_max_us = int(cfg.imu_dt_max_s * 1e6)
        self._align_us = int(cfg.align_s * 1e6)
        self._pos_timeout_us = int(cfg.position_timeout_s * 1e6)
        # the published estimate's bounds (``estimate``), as the floats it compares with
        self._max_extrapolation_s = cfg.max_extrapolation_s
        self._imu_timeout_us = cfg.imu_timeout_s * 1e6
        self._pos_timeout_us_f = cfg.position_timeout_s * 1e6
        # IMU bookkeeping
        self._t_imu: int | None = None  # the filter's time: the newest sample propagated
        self._t_in: int | None = None  # the newest sample accepted (maybe not yet propagated)
        self._batch_s = cfg.imu_batch_s
        self._gyro_last: Vec3 = (0.0, 0.0, 0.0)
        # Accumulated since the last propagation: sample count, Σdt, Σ gyro·dt, Σ accel·dt.
        self._pn = 0
        self._pdt = 0.0
        self._sgx = self._sgy = self._sgz = self._sax = self._say = self._saz = 0.0
        self._t_first_imu = 0
        # a sample that is a whole batch propagates in one call (``on_imu``); False: through
        # the sums, as the batches of several samples (the tests compare the two)
        self._sample_batches = True
        self._n_imu = 0
        self._t_cov: int | None = None  # time the covariances were last propagated to
        # The propagated states and the corrections since: for delayed measurements
        self.history = StateHistory(cfg.history_s, self._dt_max_us)
        # Position fix bookkeeping
        self._t_fix: int | None = None
        self._fix_pos: Vec3 = self._initial_pos  # type: ignore[assignment]
        self._fix_t_us = 0
        self._still_since_us: int | None = None  # the first of the still fixes in a row
        self._fix_still = False  # the fixes have said so for STILL_FOR_US
        self._relevel = False
        self._rejects = 0
        self._heading: float | None = None
        self._t_mag: int | None = None
        # Diagnostics
        self.n_refused = 0  # non-finite or malformed samples
        self.n_gated = 0  # innovations beyond the gate
        self.n_resets = 0
        # The kernels, compiled (or loaded from numba's cache) now, warmed on a copy.
        if jit:
            callable_from_kernels(P.quat_advance, P.coast, P.feed_bias, P.propagate)  # the kernels' shared helpers
            warm = state.copy()
            warm[P.W] = 1.0
            self._propagate_kernel = compiled(P.propagate, warm, self._c, 0.0, 0.0, 0.0, 0.0, 0.0, -g * 0.004,
                                              0.004, 4, 0.0, 0.0, 0.0, True, False, one_signature=True)
            self._propagate_sample = compiled(P.propagate_sample, warm, self._c, 0.0, 0.0, 0.0, 0.0, 0.0, -g, 0.004, 4,
                                              True, False, one_signature=True)
            self._extrapolate = compiled(P.extrapolate, warm, 0.001, one_signature=True)
            self._propagate_cov_kernel = compiled(propagate_covariance, warm, self._c, 0.01, one_signature=True)
            self._correct_kernel = compiled(correct, warm, self._c, 0, 0, 0.01, 1e-4, 0.01, True, one_signature=True)
            callable_from_kernels(correct)  # correct_axes calls it
            self._correct_axes_kernel = compiled(correct_axes, warm, self._c, 0, 0.01, 0.01, 0.01, 1e-4, 0.01, True,
                                                 one_signature=True)
            self._heading_kernel = compiled(correct_heading, warm, self._c, 0.01, 0.1, 0.001, one_signature=True)
        else:
            self._propagate_kernel, self._extrapolate = P.propagate, P.extrapolate
            self._propagate_sample = P.propagate_sample
            self._propagate_cov_kernel, self._correct_kernel = propagate_covariance, correct
            self._correct_axes_kernel = correct_axes
            self._heading_kernel = correct_heading

    # ================================================================= IMU (hot path)
    def on_imu(self, s: ImuSample) -> None:
        """Check and accumulate one IMU sample (delta angle, delta velocity, as EKF2 does).

        The filter itself is propagated over the accumulated interval by :meth:`_propagate`:
        when ``imu_batch_s`` has accumulated, and before anything reads or corrects the state
        (a fix, baro, mag, an estimate), so the state seen from outside is always at the
        newest sample, and every sample's dt still comes from its own timestamp (clamped).
        """
        t = s.t_us
        g = s.gyro_frd_rad_s
        gx, gy, gz = g
        ax, ay, az = s.accel_frd_m_s2
        chk = gx + gy + gz + ax + ay + az
        if chk - chk != 0.0:  # NaN or ±inf somewhere
            self.n_refused += 1
            return
        t_prev = self._t_in
        if t_prev is None:
            self._first_imu(t, gx, gy, gz, ax, ay, az)
            return
        if t <= t_prev:
            return  # duplicate or out of order: never integrate backwards
        dt = (t - t_prev) * 1e-6
        if dt > self._dt_max:
            dt = self._dt_max
        self._t_in = t
        self._gyro_last = g
        if not self._pdt and dt >= self._batch_s and self._sample_batches:
            # this sample is the whole batch (nothing accumulated): propagate on it, in one call
            # that forms its sums as ``_propagate`` would have (``propagation.propagate_sample``)
            n = s.samples_averaged
            t_fix = self._t_fix
            still = self._fix_still and self._releveling(ax, ay, az)
            entry = self._propagate_sample(
                self._s, self._c, gx, gy, gz, ax, ay, az, dt, n,
                not still and t_fix is not None and t - t_fix <= self._pos_timeout_us,
                still or t - self._t_first_imu < self._align_us)
            self._propagated(t, n, entry)
            return
        self._pn += s.samples_averaged  # raw samples: an integrating IMU's one is a mean
        self._sgx += gx * dt
        self._sgy += gy * dt
        self._sgz += gz * dt
        self._sax += ax * dt
        self._say += ay * dt
        self._saz += az * dt
        pdt = self._pdt + dt
        self._pdt = pdt
        if pdt >= self._batch_s:
            self._propagate()

    def _propagate(self) -> None:
        """Propagate attitude and position over the accumulated IMU interval (if any).

        The arithmetic is ``propagation.propagate``. What it relies on: the mean specific
        force belongs to the body frame at the interval's centroid, c before its end
        (c = (T − h)/2, h the raw sample spacing: n counts an integrating IMU's raw samples;
        0 for a single one). A world-fixed vector seen from the body turns as −ω × f, so the
        mean is carried to the frame each consumer pairs it with — the attitude one sample
        after the interval's start for the Mahony correction (as per-sample propagation pairs
        them), the end attitude for the rotation to NED. The Mahony reference is a_kin − g,
        with a_kin from the position filter while it is anchored by fixes (else plain
        gravity). Aligning at rest: fast proportional correction, no bias integration (a
        large initial error would wind the bias up); once moving (a take-off inside the
        alignment window), the boosted gain would lock onto a wrong reference. The history
        then gets the state with its rates, for delayed samples between propagations.
        """
        dt = self._pdt
        if dt <= 0.0:
            return
        n = self._pn
        t = self._t_in
        assert t is not None  # dt > 0: an IMU sample was accepted
        t_fix = self._t_fix
        lx, ly, lz = self._gyro_last
        still = self._fix_still and self._releveling(self._sax / dt, self._say / dt, self._saz / dt)
        entry = self._propagate_kernel(
            self._s, self._c, self._sgx, self._sgy, self._sgz, self._sax, self._say, self._saz, dt, n,
            lx, ly, lz, not still and t_fix is not None and t - t_fix <= self._pos_timeout_us,
            still or t - self._t_first_imu < self._align_us)
        self._sgx = self._sgy = self._sgz = self._sax = self._say = self._saz = 0.0
        self._pdt = 0.0
        self._pn = 0
        self._propagated(t, n, entry)

    def _propagated(self, t: int, n: int, entry: tuple) -> None:
        """The filter is now at ``t``, ``n`` raw samples on; its state (``entry``) into the history."""
        self._n_imu += n
        self._t_imu = t
        self.history.append(t, entry)

    def _releveling(self, ax: float, ay: float, az: float) -> bool:
        """Whether to re-level the attitude on the accelerometer now (``a*``: the interval's
        mean specific force, body frame), the fixes saying the vehicle stands still: once the
        accelerometer's tilt is 10° off the estimate's (``RELEVEL_COS_ENTER``), until it is
        within 1° (``RELEVEL_COS_EXIT``). Standing still,
        the accelerometer reads gravity alone, so it is the reference (not a_kin), at the
        alignment gain. This levels an attitude error the gyro never saw (a tilted touchdown
        the ground levels), which a_kin cannot: the velocity the tilt drags off moves a_kin
        with it (envelope row 888). Smaller disagreements (a slow vehicle accelerating, a
        hover in turbulence) are left to the flight's own correction."""
        sv = self._s
        w, qx, qy, qz = sv[P.W], sv[P.X], sv[P.Y], sv[P.Z]
        # the cosine between the mean specific force and Rᵀ (0, 0, −1), where gravity points
        # the estimate says
        f = math.sqrt(ax * ax + ay * ay + az * az)
        if f < 1e-3:
            return False
        cos = -(2.0 * (qx * qz - w * qy) * ax + 2.0 * (qy * qz + w * qx) * ay
                + (1.0 - 2.0 * (qx * qx + qy * qy)) * az) / f
        self._relevel = cos < (RELEVEL_COS_EXIT if self._relevel else RELEVEL_COS_ENTER)
        return self._relevel

    def _first_imu(self, t: int, gx: float, gy: float, gz: float,
                   ax: float, ay: float, az: float) -> None:
        yaw = self._heading if self._heading is not None else self._yaw0
        self.att.align((ax, ay, az), yaw)
        self._t_imu = self._t_in = self._t_first_imu = t
        self._t_cov = t
        self._gyro_last = (gx, gy, gz)
        self._n_imu = 1
        sv = self._s
        sv[P.RX], sv[P.RY], sv[P.RZ] = gx, gy, gz
        kf = self.kf
        self.history.append(t, (kf.px, kf.py, kf.pz, kf.vx, kf.vy, kf.vz, self.att.yaw(), 0.0, 0.0, 0.0, 0.0))

    # ================================================================= delayed corrections
    def _propagate_cov(self) -> None:
        t = self._t_imu
        if self._t_cov is None or t is None or t <= self._t_cov:
            return
        self._propagate_cov_kernel(self._s, self._c, (t - self._t_cov) * 1e-6)
        self._t_cov = t

    def _correct(self, axis: int, kind: int, innov: float, r: float, t_m: int, gate: bool) -> bool:
        """Scalar update of one axis (kind 0: position, 1: velocity) from a delayed sample."""
        delay = (self._t_imu - t_m) * 1e-6  # type: ignore[operator]
        # The correction is carried from t_m to now through Φ(delay) (position_kf.correct).
        ok, dp, dv, db = self._correct_kernel(self._s, self._c, axis, kind, innov, r, delay, gate)
        if not ok:
            self.n_gated += 1
            return False
        self.history.record((t_m, self._t_imu, axis, dp, dv, db))  # type: ignore[arg-type]
        return True

    def _correct_axes(self, kind: int, i0: float, i1: float, i2: float, r: float, t_m: int) -> bool:
        """:meth:`_correct` of the three axes, gated one by one, in one kernel call
        (``position_kf.correct_axes``): whether all three were applied."""
        t_imu = self._t_imu
        res = self._correct_axes_kernel(self._s, self._c, kind, i0, i1, i2, r,
                                        (t_imu - t_m) * 1e-6, True)  # type: ignore[operator]
        ok = True
        for axis in range(3):
            applied, dp, dv, db = res[4 * axis:4 * axis + 4]
            if applied:
                self.history.record((t_m, t_imu, axis, dp, dv, db))  # type: ignore[arg-type]
            else:
                self.n_gated += 1
                ok = False
        return ok

    # ================================================================= position fixes
    def on_position(self, s: PositionFixSample) -> None:
        px, py, pz = s.pos_ned_m
        vel = s.vel_ned_m_s
        chk = px + py + pz + s.pos_std_m
        if vel is not None:
            chk += vel[0] + vel[1] + vel[2] + s.vel_std_m_s
        if chk - chk != 0.0 or not s.pos_std_m >= 0.0 or (vel is not None and not s.vel_std_m_s >= 0.0):
            self.n_refused += 1
            return
        self._fix_pos = (px, py, pz)
        if vel is not None and vel[0] * vel[0] + vel[1] * vel[1] + vel[2] * vel[2] < STILL_SPEED2:
            if self._still_since_us is None:
                self._still_since_us = s.t_us
            self._fix_still = s.t_us - self._still_since_us >= STILL_FOR_US
        else:
            self._still_since_us = None
            self._fix_still = self._relevel = False
        self._fix_t_us = s.t_us
        if self._pn:
            self._propagate()
        if self._t_imu is None:
            self._reset_to_fix(s, 0.0)
            self._t_fix = s.t_us
            return
        t_m = self.history.measurement_time(s.t_us, self._t_imu)
        if t_m is None:
            return
        self._propagate_cov()
        if self._t_fix is None:
            # First fix: the filter starts from the known initial position (the vehicle at
            # home), so fuse it like any other unless it disagrees beyond the gate.
            fresh = True
        else:
            fresh = self._t_imu - self._t_fix <= self._pos_timeout_us
        if not fresh or self._rejects >= self.cfg.max_rejected_fixes:
            # Back from a dropout, or persistent disagreement: take the fix as truth.
            self._reset_to_fix(s, (self._t_imu - t_m) * 1e-6)
            self._t_fix = self._t_imu
            self._rejects = 0
            return
        hist = self.history.state_at(t_m)
        ok = self._correct_axes(0, px - hist[0], py - hist[1], pz - hist[2], _pos_var(s), t_m)
        if vel is not None:
            hist = self.history.state_at(t_m)
            ok &= self._correct_axes(1, vel[0] - hist[3], vel[1] - hist[4], vel[2] - hist[5], _vel_var(s), t_m)
        if ok:
            self._rejects = 0
            self._t_fix = self._t_imu
        else:
            self._rejects += 1

    def _reset_to_fix(self, s: PositionFixSample, delay_s: float) -> None:
        kf = self.kf
        vel = s.vel_ned_m_s
        if vel is not None:
            kf.vx, kf.vy, kf.vz = vel
        kf.px = s.pos_ned_m[0] + kf.vx * delay_s
        kf.py = s.pos_ned_m[1] + kf.vy * delay_s
        kf.pz = s.pos_ned_m[2] + kf.vz * delay_s
        pos_var = _pos_var(s)
        vel_var = _vel_var(s) if vel is not None else None
        kf.reset(pos_var=pos_var, vel_var=vel_var)
        sv = self._s
        sv[P.LVX], sv[P.LVY], sv[P.LVZ] = kf.vx, kf.vy, kf.vz  # a reset is not an acceleration
        # The history no longer describes this trajectory: restart it at the reset.
        self.history.restart(self._t_imu, (kf.px, kf.py, kf.pz, kf.vx, kf.vy, kf.vz, self.att.yaw(),
                                           0.0, 0.0, 0.0, 0.0))
        self.n_resets += 1

    # ================================================================= barometer
    def on_baro(self, s: BaroSample) -> None:
        if not self.cfg.use_baro:
            return
        alt = s.alt_m
        if alt - alt != 0.0:
            self.n_refused += 1
            return
        if self._pn:
            self._propagate()
        t_m = self.history.measurement_time(s.t_us, self._t_imu)
        if t_m is None:
            return
        self._propagate_cov()
        hist = self.history.state_at(t_m)
        r = self.cfg.baro_std_m * self.cfg.baro_std_m
        self._correct(2, 0, -alt - hist[2], r, t_m, True)

    # ================================================================= magnetometer
    def on_mag(self, s: MagSample) -> None:
        h = s.heading_rad
        if h - h != 0.0:
            self.n_refused += 1
            return
        self._heading = h
        if self._pn:
            self._propagate()
        t_m = self.history.measurement_time(s.t_us, self._t_imu)
        if t_m is None:
            return
        cfg = self.cfg
        t_prev = self._t_mag
        self._t_mag = t_m
        if t_prev is None or t_m <= t_prev:
            dt = 0.02
        else:
            dt = min((t_m - t_prev) * 1e-6, 0.5)
        kp, ki = cfg.mag_kp, cfg.mag_ki
        if t_m - self._t_first_imu < self._align_us:
            kp *= cfg.align_gain
            ki = 0.0
        yaw_then = self.history.yaw_at(t_m)
        err = (h - yaw_then + math.pi) % _TWO_PI - math.pi
        applied = self._heading_kernel(self._s, self._c, err, 1.0 - math.exp(-kp * dt), ki * dt)
        self.history.record((t_m, self._t_imu, 3, applied, 0.0, 0.0))  # type: ignore[arg-type]

    # ================================================================= output
    def estimate(self, t_us: int) -> StateEstimate:
        if self._pn:
            self._propagate()
        t_imu = self._t_imu
        d = 0.0
        if t_imu is not None and t_us > t_imu:
            # Extrapolate from the newest IMU sample to the requested time (bounded).
            d = (t_us - t_imu) * 1e-6
            if d > self._max_extrapolation_s:
                d = self._max_extrapolation_s
        px, py, pz, vx, vy, vz, w, x, y, z, rx, ry, rz, yaw = self._extrapolate(self._s, d)
        att_ok = t_imu is not None and self._n_imu >= 10 and t_us - t_imu <= self._imu_timeout_us
        t_fix = self._t_fix
        pos_ok = t_fix is not None and t_us - t_fix <= self._pos_timeout_us_f
        heading = self._heading
        # StateEstimate's fields in order (t_us, pos, vel, q, rate, yaw, pos_meas,
        # pos_meas_t_us, heading_meas, attitude_valid, position_valid): built at 250 Hz
        return _state_estimate(t_us, (px, py, pz), (vx, vy, vz), (w, x, y, z), (rx, ry, rz), yaw,
                               self._fix_pos, self._fix_t_us, yaw if heading is None else heading,
                               att_ok, pos_ok)

    # ================================================================= diagnostics
    @property
    def n_stale(self) -> int:
        """Samples older than the history, dropped."""
        return self.history.n_stale

    @property
    def gyro_bias_frd_rad_s(self) -> Vec3:
        if self._pn:
            self._propagate()
        return (self.att.bx, self.att.by, self.att.bz)

    @property
    def accel_bias_ned_m_s2(self) -> Vec3:
        if self._pn:
            self._propagate()
        return (self.kf.bx, self.kf.by, self.kf.bz)


# A fix this slow says the vehicle stands still; then an attitude this far from the
# accelerometer's tilt is re-levelled on it, down to the exit angle (Estimator._releveling).
STILL_SPEED2 = 0.2 * 0.2
STILL_FOR_US = 200_000
RELEVEL_COS_ENTER = math.cos(math.radians(10.0))
RELEVEL_COS_EXIT = math.cos(math.radians(1.0))

# A source may claim to be exact (a noise-free simulated sensor claims σ = 0); the filter
# still needs a non-zero measurement variance, so claims are floored.
POS_STD_FLOOR_M = 1e-4
VEL_STD_FLOOR_M_S = 1e-3


def _pos_var(s: PositionFixSample) -> float:
    std = s.pos_std_m if s.pos_std_m > POS_STD_FLOOR_M else POS_STD_FLOOR_M
    return std * std


def _vel_var(s: PositionFixSample) -> float:
    std = s.vel_std_m_s if s.vel_std_m_s > VEL_STD_FLOOR_M_S else VEL_STD_FLOOR_M_S
    return std * std
