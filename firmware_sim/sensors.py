"""The sensor bus: IMU, position fix (GPS-like or motion-capture-like), barometer, magnetometer.

Each sensor measures the true state when it is due (its own rate, on the integer-µs grid),
adds its noise, and delivers the sample ``latency`` later; the sample's ``t_us`` is the time of
measurement. Frames and units as in ``firmware_sim.bus`` (NED, FRD, SI).

Noise models (discrete, per sample at rate ``f``):

- IMU: ``gyro = ω̄ + b_g + σ_g n`` with ``σ_g = N_g √f`` (noise density ``N_g`` in
  rad/s/√Hz) and a random-walk bias ``b_g ← b_g + K_g √(1/f) n`` (``K_g`` in rad/s²/√Hz);
  the accelerometer likewise, on the specific force in FRD. The IMU samples the truth at
  ``rate_hz`` and delivers at ``output_rate_hz`` = f the mean ω̄ of the raw samples since its
  last delivery (PX4's integrated IMU); white noise averaged over a period has exactly the
  σ above, so it is drawn once per delivery.
- Position fix: white noise of the configured 1-σ per axis (horizontal, vertical), velocity
  noise where the source gives velocity (GPS), independent per-sample dropouts.
- Barometer: altitude above home with white noise and a random-walk drift, pressure from the
  ISA troposphere ``p = p0 (1 − 2.25577e-5 h)^5.25588``.
- Magnetometer: earth field rotated into FRD plus white noise, and the heading (yaw against
  north, declination zero) plus white noise.

Faults (``firmware_sim.bus``), applied after the noise is drawn so a fault never shifts the
random sequence of later samples: ``SensorDropout`` (nothing delivered in the window),
``SensorStuck`` (the last good sample's values repeat, with fresh timestamps),
``SensorBiasStep`` (added to the sensor's main vector: gyro for the IMU, position for the fix;
first component to baro altitude and to mag heading), ``SensorGarbage`` (values uniform over
the sensor's range, unrelated to the truth), ``SensorIntermittent`` (each sample lost with a
probability), ``SensorSlow`` (only every n-th sample delivered), ``SensorDelayed`` (extra
latency). Dropout, stuck, garbage and intermittent windows mark the sensor unhealthy in
``SensorStatus`` (what a driver's timeout and plausibility checks see); a bias step, a slow or
a delayed sensor does not (its data look plausible). Faults may be added and cleared while
running (``add_fault``, ``clear_faults``): the daemon's failure injection does that. The
garbage values and intermittent losses draw from their own generators (seed slot ``faults``),
so a fault never shifts the noise of any sensor.

``set_noise_scale(k)`` multiplies every white-noise σ, bias random walk and drift of the
profile by ``k`` from the next sample on (the σ a fix claims scales with it).
"""

from __future__ import annotations

import math
from collections import deque
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np

from firmware_sim.bus import (
    BaroSample,
    FixKind,
    ImuSample,
    MagSample,
    PositionFixSample,
    SensorBiasStep,
    SensorDelayed,
    SensorDropout,
    SensorGarbage,
    SensorId,
    SensorIntermittent,
    SensorSample,
    SensorSlow,
    SensorStatus,
    SensorStuck,
    SensorWindow,
)
from firmware_sim.noise import NormalStream, UniformStream
from firmware_sim.profile import BaroConfig, ImuConfig, MagConfig, PositionFixConfig, SensorsConfig
from qsconfig.positional import positional_builder

# Order of the per-source generators spawned from the run's seed; fixed, so adding a sensor
# or a gust never changes the noise another source sees.
SEED_SLOTS = ("imu", "gps", "mocap", "baro", "mag", "wind", "faults", "spare2")

_END = 1 << 62
_IMU, _POSITION, _BARO, _MAG = SensorId.IMU, SensorId.POSITION, SensorId.BARO, SensorId.MAG


# The per-sample messages, built positionally through their slots (qsconfig.positional):
# the frozen dataclass's ``__init__`` costs more than the sensor's arithmetic. Same objects as
# ``cls(**fields)`` (a test compares whole flights).
_imu_sample = positional_builder(ImuSample)
_fix_sample = positional_builder(PositionFixSample)
_baro_sample_of = positional_builder(BaroSample)
_mag_sample = positional_builder(MagSample)


def _grid_period_us(sid: SensorId, rate_hz: float, physics_period_us: int) -> int:
    """The period of ``rate_hz`` in µs; every measurement must fall on a physics tick, so a
    rate that would not is refused."""
    period_us = round(1e6 / rate_hz)
    if period_us % physics_period_us or abs(period_us - 1e6 / rate_hz) > 1e-6:
        raise ValueError(f"sensors.{sid.value}: rate {rate_hz:g} Hz is not a whole number of "
                         f"physics periods ({physics_period_us} µs)")
    return period_us


class _Channel:
    """Scheduling, latency queue and faults shared by every sensor."""

    __slots__ = ("sid", "enabled", "period_us", "latency_us", "next_us", "queue", "dropouts",
                 "stucks", "biases", "last_good", "drop_p", "uniform", "garbage", "intermittent",
                 "slow", "delayed", "runtime", "slow_count", "flagged")

    def __init__(self, sid: SensorId, enabled: bool, rate_hz: float, latency_s: float,
                 physics_period_us: int, drop_p: float, rng: np.random.Generator | None) -> None:
        self.sid = sid
        self.enabled = enabled
        self.period_us = _grid_period_us(sid, rate_hz, physics_period_us)
        self.latency_us = round(latency_s * 1e6)
        self.next_us = 0
        self.queue: deque[tuple[int, SensorSample]] = deque()
        self.dropouts: list[tuple[int, int]] = []
        self.stucks: list[tuple[int, int]] = []
        self.biases: list[tuple[int, tuple[float, float, float]]] = []
        self.last_good: SensorSample | None = None
        self.drop_p = drop_p
        self.uniform = UniformStream(rng) if rng is not None and drop_p > 0.0 else None
        # the rarer faults: windows (start, end) with an argument; ``runtime`` is True while
        # any is set, so a healthy sensor pays one test per sample for all of them
        self.garbage: list[tuple[int, int]] = []
        self.intermittent: list[tuple[int, int, float]] = []
        self.slow: list[tuple[int, int, int]] = []
        self.delayed: list[tuple[int, int, int]] = []
        self.runtime = False
        self.slow_count = 0
        self.flagged = False  # ever given a fault that can mark it unhealthy (cheap test first)

    def refresh(self) -> None:
        self.runtime = bool(self.garbage or self.intermittent or self.slow or self.delayed)

    def clear(self, t_us: int) -> None:
        """End every fault of this sensor at ``t_us`` (samples measured from then are healthy)."""
        self.dropouts = [(a, min(b, t_us)) for a, b in self.dropouts if a < t_us]
        self.stucks = [(a, min(b, t_us)) for a, b in self.stucks if a < t_us]
        self.garbage = [(a, min(b, t_us)) for a, b in self.garbage if a < t_us]
        self.biases = []
        self.intermittent, self.slow, self.delayed = [], [], []
        self.refresh()

    def unhealthy(self, t_us: int) -> bool:
        if self.in_window(self.dropouts, t_us) or self.in_window(self.stucks, t_us):
            return True
        if self.in_window(self.garbage, t_us):
            return True
        return any(a <= t_us < b for a, b, _ in self.intermittent)

    def in_window(self, windows: list[tuple[int, int]], t_us: int) -> bool:
        for a, b in windows:
            if a <= t_us < b:
                return True
        return False

    def bias_at(self, t_us: int) -> tuple[float, float, float] | None:
        bx = by = bz = 0.0
        hit = False
        for start, (x, y, z) in self.biases:
            if t_us >= start:
                bx, by, bz, hit = bx + x, by + y, bz + z, True
        return (bx, by, bz) if hit else None


class SensorBus:
    """All sensors of one vehicle; ``poll`` is called by the simulator facade."""

    def __init__(self, cfg: SensorsConfig, *, position_source: FixKind | None,
                 physics_period_us: int, seeds: dict[str, np.random.SeedSequence],
                 faults: Sequence[object] = ()) -> None:
        self.cfg = cfg
        self.imu_cfg: ImuConfig = cfg.imu
        self.fix_cfg: PositionFixConfig = cfg.position(position_source)
        self.baro_cfg: BaroConfig = cfg.baro
        self.mag_cfg: MagConfig = cfg.mag
        fix_slot = "gps" if self.fix_cfg.kind is FixKind.GPS else "mocap"
        # per source: one generator for the noise, one for the dropouts
        gens = {k: [np.random.default_rng(c) for c in seeds[k].spawn(2)]
                for k in ("imu", fix_slot, "baro", "mag")}
        pp = physics_period_us
        ic = self.imu_cfg
        # The IMU channel schedules deliveries (output rate); raw sampling has its own grid.
        self.imu_raw_period_us = _grid_period_us(_IMU, ic.rate_hz, pp)
        self.channels = {
            SensorId.IMU: _Channel(SensorId.IMU, ic.enabled, ic.output_rate_hz or ic.rate_hz,
                                   ic.latency_s, pp, 0.0, None),
            SensorId.POSITION: _Channel(SensorId.POSITION, self.fix_cfg.enabled, self.fix_cfg.rate_hz,
                                        self.fix_cfg.latency_s, pp, self.fix_cfg.dropout_probability,
                                        gens[fix_slot][1]),
            SensorId.BARO: _Channel(SensorId.BARO, self.baro_cfg.enabled, self.baro_cfg.rate_hz,
                                    self.baro_cfg.latency_s, pp, 0.0, None),
            SensorId.MAG: _Channel(SensorId.MAG, self.mag_cfg.enabled, self.mag_cfg.rate_hz,
                                   self.mag_cfg.latency_s, pp, 0.0, None),
        }
        self._ch_imu, self._ch_fix, self._ch_baro, self._ch_mag = (
            self.channels[s] for s in (_IMU, _POSITION, _BARO, _MAG))
        self._n_imu = NormalStream(gens["imu"][0])
        self._n_fix = NormalStream(gens[fix_slot][0])
        self._n_baro = NormalStream(gens["baro"][0])
        self._n_mag = NormalStream(gens["mag"][0])
        # Raw IMU samples since the last delivery: count, newest instant, Σ rate, Σ specific force
        self._raw_n = 0
        self._raw_t_us = -1
        self._raw_gx = self._raw_gy = self._raw_gz = self._raw_ax = self._raw_ay = self._raw_az = 0.0
        self.gyro_bias = list(ic.gyro_initial_bias_rad_s)
        self.accel_bias = list(ic.accel_initial_bias_m_s2)
        self.baro_drift_m = 0.0
        self.set_noise_scale(1.0)
        fgen = [np.random.default_rng(c) for c in seeds["faults"].spawn(len(SensorId))]
        self._fault_u = {sid: UniformStream(g) for sid, g in zip(SensorId, fgen)}
        for f in faults:
            self.add_fault(f)
        self._present = frozenset(s for s, ch in self.channels.items() if ch.enabled)
        self._status_cache: dict[frozenset[SensorId], SensorStatus] = {}

    def add_fault(self, f: object) -> None:
        """Add a sensor fault (a ``firmware_sim.bus`` fault naming a sensor); others are ignored."""
        sensor = getattr(f, "sensor", None)
        if sensor is None:
            return
        ch = self.channels[sensor]
        if isinstance(f, SensorBiasStep):
            bx, by, bz = f.bias
            ch.biases.append((f.start_us, (float(bx), float(by), float(bz))))
            return
        if not isinstance(f, SensorWindow):
            return  # no other fault names a sensor
        window = (f.start_us, _END if f.end_us is None else f.end_us)
        ch.flagged = ch.flagged or isinstance(f, (SensorDropout, SensorStuck, SensorGarbage, SensorIntermittent))
        if isinstance(f, SensorDropout):
            ch.dropouts.append(window)
        elif isinstance(f, SensorStuck):
            ch.stucks.append(window)
        elif isinstance(f, SensorGarbage):
            ch.garbage.append(window)
        elif isinstance(f, SensorIntermittent):
            ch.intermittent.append((*window, float(f.drop_probability)))
        elif isinstance(f, SensorSlow):
            ch.slow.append((*window, max(1, int(f.rate_divisor))))
        elif isinstance(f, SensorDelayed):
            ch.delayed.append((*window, max(0, int(f.extra_latency_us))))
        ch.refresh()

    def unhealthy(self, sid: SensorId, t_us: int) -> bool:
        """Whether ``sid`` is unhealthy at ``t_us`` (as ``status`` says; cheap when it never was)."""
        ch = self.channels[sid]
        return ch.flagged and ch.unhealthy(t_us)

    def healthy_poller(self, sid: SensorId) -> Callable[[int, Sequence[float], Any], SensorSample | None]:
        """``poll(sid, …)`` of one sensor that withholds a sample while ``unhealthy(sid, t_us)``
        (what the stack's driver rejects), bound once: the runtime's per-sample task."""
        ch = self.channels[sid]
        poll = self.poll

        def poll_healthy(t_us: int, state: Sequence[float], sim: Any) -> SensorSample | None:
            sample = poll(sid, t_us, state, sim)
            if sample is not None and ch.flagged and ch.unhealthy(t_us):
                return None
            return sample

        return poll_healthy

    def clear_faults(self, sensor: SensorId, t_us: int) -> None:
        """End every fault of ``sensor`` at ``t_us`` (failure injection's ``ok``)."""
        self.channels[sensor].clear(t_us)

    def set_noise_scale(self, k: float) -> None:
        """Scale every noise σ, bias random walk and drift of the profile by ``k`` ≥ 0."""
        if not (k >= 0.0 and math.isfinite(k)):
            raise ValueError("noise scale must be finite and >= 0")
        ic = self.imu_cfg
        dt = self.channels[SensorId.IMU].period_us * 1e-6  # noise of the delivered mean
        self._sg = k * ic.gyro_noise_density_rad_s_rthz / math.sqrt(dt)
        self._sa = k * ic.accel_noise_density_m_s2_rthz / math.sqrt(dt)
        self._kg = k * ic.gyro_bias_random_walk_rad_s2_rthz * math.sqrt(dt)
        self._ka = k * ic.accel_bias_random_walk_m_s3_rthz * math.sqrt(dt)
        self._kb = k * self.baro_cfg.drift_random_walk_m_rts * math.sqrt(
            self.channels[SensorId.BARO].period_us * 1e-6)
        self.noise_scale = self._nk = float(k)

    # ------------------------------------------------------------------ status

    def status(self, t_us: int) -> SensorStatus:
        # (only a flagged channel has the windows that make it unhealthy: the others are skipped;
        # read at 50 Hz by the commander, each set of unhealthy sensors built once)
        bad = frozenset(s for s, ch in self.channels.items() if ch.flagged and ch.unhealthy(t_us))
        st = self._status_cache.get(bad)
        if st is None:
            st = SensorStatus(present=self._present, healthy=self._present - bad)
            self._status_cache[bad] = st
        return st

    def period_us(self, sid: SensorId) -> int:
        """Measurement period; 0 for a sensor the profile disables (nothing to schedule)."""
        ch = self.channels[sid]
        return ch.period_us if ch.enabled else 0

    # ------------------------------------------------------------------ polling

    def poll(self, sid: SensorId, t_us: int, state: Sequence[float], sim) -> SensorSample | None:
        """Measure if due at ``t_us``; return the oldest sample whose latency has elapsed.

        ``state`` is the 13-float rigid-body state measured; ``sim`` gives the specific force
        (``sim.specific_force_frd()``), only asked for when the IMU measures.
        """
        # identity tests, not a dict lookup: hashing an Enum member runs Python code
        ch = (self._ch_imu if sid is _IMU else self._ch_fix if sid is _POSITION
              else self._ch_baro if sid is _BARO else self._ch_mag)
        if not ch.enabled:
            return None
        if t_us >= ch.next_us:
            ch.next_us = (t_us // ch.period_us + 1) * ch.period_us
            sample = self._measure(sid, ch, t_us, state, sim)
            if sample is not None:
                latency = ch.latency_us
                if ch.runtime:
                    sample, latency = self._runtime_faults(sid, ch, t_us, sample, latency)
                if sample is None:
                    pass
                elif latency == 0 and not ch.queue:
                    return sample
                else:
                    ch.queue.append((t_us + latency, sample))
        q = ch.queue
        if q and q[0][0] <= t_us:
            return q.popleft()[1]
        return None

    def imu_raw(self, t_us: int, s: Sequence[float], sf: Sequence[float]) -> None:
        """Take the raw IMU sample at ``t_us`` (a multiple of ``imu_raw_period_us``) of state
        ``s`` and specific force ``sf``, true values only: the noise is drawn per delivered
        sample. The simulator calls this after each physics step that ends on the raw grid;
        a delivery takes its own instant's sample if that has not been taken."""
        if t_us == self._raw_t_us:
            return
        self._raw_t_us = t_us
        self._raw_n += 1
        self._raw_gx += s[10]
        self._raw_gy += s[11]
        self._raw_gz += s[12]
        self._raw_ax += sf[0]
        self._raw_ay += sf[1]
        self._raw_az += sf[2]

    def _measure(self, sid, ch: _Channel, t_us: int, state, sim) -> SensorSample | None:
        sample: SensorSample
        if sid is _IMU:
            if self._raw_t_us != t_us:
                self.imu_raw(t_us, state, sim.specific_force_frd())
            sample = self._imu(t_us)
        elif sid is _POSITION:
            sample = self._fix(t_us, state)
        elif sid is _BARO:
            sample = self._baro(t_us, state)
        else:
            sample = self._mag(t_us, state)
        if ch.uniform is not None and ch.uniform.next() < ch.drop_p:
            return None
        if ch.dropouts and ch.in_window(ch.dropouts, t_us):
            return None
        if ch.stucks and ch.in_window(ch.stucks, t_us):
            return _restamp(ch.last_good, t_us) if ch.last_good is not None else None
        if ch.biases:
            b = ch.bias_at(t_us)
            if b is not None:
                sample = _with_bias(sample, b, self.baro_cfg)
        ch.last_good = sample
        return sample

    def _runtime_faults(self, sid: SensorId, ch: _Channel, t_us: int, sample: SensorSample,
                        latency: int) -> tuple[SensorSample | None, int]:
        """Garbage, intermittent, slow and delayed windows, on a sample already measured."""
        for a, b in ch.garbage:
            if a <= t_us < b:
                sample = _garbage(sample, self._fault_u[sid], self.baro_cfg)
                break
        for a, b, p in ch.intermittent:
            if a <= t_us < b and self._fault_u[sid].next() < p:
                return None, latency
        for a, b, n in ch.slow:
            if a <= t_us < b:
                ch.slow_count += 1
                if ch.slow_count % n:
                    return None, latency
                break
        for a, b, extra in ch.delayed:
            if a <= t_us < b:
                latency += extra
                break
        return sample, latency

    def _imu(self, t_us: int) -> ImuSample:
        """Deliver the mean of the raw samples taken since the last delivery, plus noise."""
        n = self._raw_n
        inv = 1.0 / n
        mgx, mgy, mgz = self._raw_gx * inv, self._raw_gy * inv, self._raw_gz * inv
        mfx, mfy, mfz = self._raw_ax * inv, self._raw_ay * inv, self._raw_az * inv
        self._raw_n = 0
        self._raw_gx = self._raw_gy = self._raw_gz = self._raw_ax = self._raw_ay = self._raw_az = 0.0
        # 12 normals a sample, always: white noise (gyro, accel) then bias steps (gyro, accel)
        b, i = self._n_imu.take(12)
        wg0, wg1, wg2, wa0, wa1, wa2, rg0, rg1, rg2, ra0, ra1, ra2 = b[i:i + 12]
        bg, ba = self.gyro_bias, self.accel_bias
        sg, sa, kg, ka = self._sg, self._sa, self._kg, self._ka
        gyro = (mgx + bg[0] + sg * wg0, mgy + bg[1] + sg * wg1, mgz + bg[2] + sg * wg2)
        accel = (mfx + ba[0] + sa * wa0, mfy + ba[1] + sa * wa1, mfz + ba[2] + sa * wa2)
        bg[0] += kg * rg0
        bg[1] += kg * rg1
        bg[2] += kg * rg2
        ba[0] += ka * ra0
        ba[1] += ka * ra1
        ba[2] += ka * ra2
        return _imu_sample(t_us, accel, gyro, n)

    def _fix(self, t_us: int, s) -> PositionFixSample:
        c = self.fix_cfg
        k = self._nk
        sh, sv = k * c.pos_noise_std_m, k * c.vertical_std_m
        n1, n2, n3 = self._n_fix.next3()
        pos = (s[0] + sh * n1, s[1] + sh * n2, s[2] + sv * n3)
        vel = None
        if c.has_velocity:
            m1, m2, m3 = self._n_fix.next3()
            sw = k * c.vel_noise_std_m_s
            vel = (s[3] + sw * m1, s[4] + sw * m2, s[5] + sw * m3)
        return _fix_sample(t_us, c.kind, pos, vel, sh, k * c.vel_noise_std_m_s)

    def _baro(self, t_us: int, s) -> BaroSample:
        c = self.baro_cfg
        if self._kb > 0.0:
            self.baro_drift_m += self._kb * self._n_baro.next()
        alt = -s[2] + self.baro_drift_m + self._nk * c.alt_noise_std_m * self._n_baro.next()
        return _baro_sample(t_us, alt, c)

    def _mag(self, t_us: int, s) -> MagSample:
        c = self.mag_cfg
        qw, qx, qy, qz = s[6], s[7], s[8], s[9]
        bn, be, bd = c.earth_field_ned_gauss
        xx, yy, zz = qx * qx, qy * qy, qz * qz
        # Rᵀ b: world → body
        fx = (1.0 - 2.0 * (yy + zz)) * bn + 2.0 * (qx * qy + qw * qz) * be + 2.0 * (qx * qz - qw * qy) * bd
        fy = 2.0 * (qx * qy - qw * qz) * bn + (1.0 - 2.0 * (xx + zz)) * be + 2.0 * (qy * qz + qw * qx) * bd
        fz = 2.0 * (qx * qz + qw * qy) * bn + 2.0 * (qy * qz - qw * qx) * be + (1.0 - 2.0 * (xx + yy)) * bd
        n1, n2, n3 = self._n_mag.next3()
        sf = self._nk * c.field_noise_std_gauss
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (yy + zz))
        heading = yaw + self._nk * c.heading_noise_std_rad * self._n_mag.next()
        heading = (heading + math.pi) % (2.0 * math.pi) - math.pi
        return _mag_sample(t_us, heading, (fx + sf * n1, fy + sf * n2, fz + sf * n3))


def _baro_sample(t_us: int, alt_m: float, c: BaroConfig) -> BaroSample:
    base = 1.0 - 2.25577e-5 * alt_m
    p = c.home_pressure_pa * (base ** 5.25588 if base > 0.0 else 0.0)
    return _baro_sample_of(t_us, p, alt_m, c.temperature_c - 0.0065 * alt_m)


def _restamp(sample: SensorSample, t_us: int) -> SensorSample:
    if isinstance(sample, ImuSample):
        return ImuSample(t_us=t_us, accel_frd_m_s2=sample.accel_frd_m_s2,
                         gyro_frd_rad_s=sample.gyro_frd_rad_s, samples_averaged=sample.samples_averaged)
    if isinstance(sample, PositionFixSample):
        return PositionFixSample(t_us=t_us, kind=sample.kind, pos_ned_m=sample.pos_ned_m,
                                 vel_ned_m_s=sample.vel_ned_m_s, pos_std_m=sample.pos_std_m,
                                 vel_std_m_s=sample.vel_std_m_s)
    if isinstance(sample, BaroSample):
        return BaroSample(t_us=t_us, pressure_pa=sample.pressure_pa, alt_m=sample.alt_m,
                          temperature_c=sample.temperature_c)
    return MagSample(t_us=t_us, heading_rad=sample.heading_rad,
                     field_frd_gauss=sample.field_frd_gauss)


def _add3(v, b):
    return (v[0] + b[0], v[1] + b[1], v[2] + b[2])


def _with_bias(sample: SensorSample, b: tuple[float, float, float], baro: BaroConfig) -> SensorSample:
    if isinstance(sample, ImuSample):
        return ImuSample(t_us=sample.t_us, accel_frd_m_s2=sample.accel_frd_m_s2,
                         gyro_frd_rad_s=_add3(sample.gyro_frd_rad_s, b),
                         samples_averaged=sample.samples_averaged)
    if isinstance(sample, PositionFixSample):
        return PositionFixSample(t_us=sample.t_us, kind=sample.kind,
                                 pos_ned_m=_add3(sample.pos_ned_m, b),
                                 vel_ned_m_s=sample.vel_ned_m_s, pos_std_m=sample.pos_std_m,
                                 vel_std_m_s=sample.vel_std_m_s)
    if isinstance(sample, BaroSample):
        # the fault shifts the altitude the sensor computes; its pressure follows
        return _baro_sample(sample.t_us, sample.alt_m + b[0], baro)
    h = (sample.heading_rad + b[0] + math.pi) % (2.0 * math.pi) - math.pi
    return MagSample(t_us=sample.t_us, heading_rad=h, field_frd_gauss=sample.field_frd_gauss)


# Ranges of garbage values: a 16 g / 2000 °/s IMU, a fix anywhere within 1 km of home, a baro
# altitude anywhere within 1 km, any heading.
_GARBAGE_ACCEL_M_S2 = 16.0 * 9.80665
_GARBAGE_GYRO_RAD_S = math.radians(2000.0)
_GARBAGE_POS_M = 1000.0
_GARBAGE_VEL_M_S = 50.0
_GARBAGE_ALT_M = 1000.0


def _garbage(sample: SensorSample, u: UniformStream, baro: BaroConfig) -> SensorSample:
    def sym(half: float) -> float:
        return (2.0 * u.next() - 1.0) * half

    def vec(half: float) -> tuple[float, float, float]:
        return (sym(half), sym(half), sym(half))

    if isinstance(sample, ImuSample):
        return ImuSample(t_us=sample.t_us, accel_frd_m_s2=vec(_GARBAGE_ACCEL_M_S2),
                         gyro_frd_rad_s=vec(_GARBAGE_GYRO_RAD_S),
                         samples_averaged=sample.samples_averaged)
    if isinstance(sample, PositionFixSample):
        vel = None if sample.vel_ned_m_s is None else vec(_GARBAGE_VEL_M_S)
        return PositionFixSample(t_us=sample.t_us, kind=sample.kind, pos_ned_m=vec(_GARBAGE_POS_M),
                                 vel_ned_m_s=vel, pos_std_m=sample.pos_std_m,
                                 vel_std_m_s=sample.vel_std_m_s)
    if isinstance(sample, BaroSample):
        return _baro_sample(sample.t_us, sym(_GARBAGE_ALT_M), baro)
    return MagSample(t_us=sample.t_us, heading_rad=sym(math.pi), field_frd_gauss=vec(1.0))
