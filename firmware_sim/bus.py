"""The sensor bus: every message that crosses between the simulated hardware and the stack.

This file is the contract between ``firmware_sim`` and ``quadsitl`` (like PX4's ``msg/``):
sensor samples flow out of the simulator, actuator commands flow in, faults are injected as
data. The flight stack imports this module and ``rotations`` and nothing else of the
simulator.

Frames and units: world NED, body FRD, SI units; timestamps are integer microseconds of
simulated time since boot (``t_us``). Vectors are tuples of floats, not numpy arrays: these
objects are built and read every tick, where small arrays cost far more than scalars.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass

from firmware_sim.rotations import Quat, Vec3

# --------------------------------------------------------------------------- true state


@dataclass(frozen=True, slots=True, kw_only=True)
class TrueState:
    """The simulator's exact state — for evaluation and logging only, never for control."""

    t_us: int
    pos_ned_m: Vec3
    vel_ned_m_s: Vec3
    q_ned_frd: Quat
    rate_frd_rad_s: Vec3
    specific_force_frd_m_s2: Vec3  # what an ideal accelerometer reads
    rotor_thrust_n: tuple[float, ...]  # actual (lagged, limited) rotor thrusts
    wind_ned_m_s: Vec3
    on_ground: bool


# --------------------------------------------------------------------------- sensors


class SensorId(enum.Enum):
    IMU = "imu"
    POSITION = "position"
    BARO = "baro"
    MAG = "mag"


class FixKind(enum.Enum):
    GPS = "gps"  # metre-level noise, 5–10 Hz class, with velocity
    MOCAP = "mocap"  # millimetre-level noise, 100 Hz class, position only


@dataclass(frozen=True, slots=True, kw_only=True)
class ImuSample:
    t_us: int  # time of measurement (already includes the sensor's latency on delivery)
    accel_frd_m_s2: Vec3  # specific force, body FRD
    gyro_frd_rad_s: Vec3
    # How many raw samples (at the IMU's sampling rate, the newest at ``t_us``) this one is
    # the mean of: an integrating IMU delivers delta angle and delta velocity over its output
    # period divided by that period (as PX4's sensor pipeline does), 1 for a raw sample.
    samples_averaged: int = 1


@dataclass(frozen=True, slots=True, kw_only=True)
class PositionFixSample:
    t_us: int
    kind: FixKind
    pos_ned_m: Vec3  # relative to home
    vel_ned_m_s: Vec3 | None  # None where the source gives no velocity (motion capture)
    pos_std_m: float  # 1-σ the source claims, for the estimator
    vel_std_m_s: float


@dataclass(frozen=True, slots=True, kw_only=True)
class BaroSample:
    t_us: int
    pressure_pa: float
    alt_m: float  # altitude above home, positive up, as the sensor computes it
    temperature_c: float


@dataclass(frozen=True, slots=True, kw_only=True)
class MagSample:
    t_us: int
    heading_rad: float  # yaw measured against north, for the estimator
    field_frd_gauss: Vec3


SensorSample = ImuSample | PositionFixSample | BaroSample | MagSample


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorStatus:
    """Present/healthy per sensor, as SYS_STATUS reports it; changes with faults."""

    present: frozenset[SensorId]
    healthy: frozenset[SensorId]


# --------------------------------------------------------------------------- actuators


@dataclass(frozen=True, slots=True, kw_only=True)
class ActuatorCommand:
    t_us: int
    rotor_thrust_n: tuple[float, ...]  # commanded thrust per rotor, rotor order as in profile


# --------------------------------------------------------------------------- events


class GroundEventKind(enum.Enum):
    TOUCHDOWN = "touchdown"
    LIFTOFF = "liftoff"
    HARD_IMPACT = "hard_impact"


@dataclass(frozen=True, slots=True, kw_only=True)
class GroundEvent:
    t_us: int
    kind: GroundEventKind
    impact_speed_m_s: float


# --------------------------------------------------------------------------- faults


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorWindow:
    """A fault of ``sensor`` over [start_us, end_us); the subclasses say what it does."""

    sensor: SensorId
    start_us: int
    end_us: int | None = None  # None: for the rest of the run


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorDropout(SensorWindow):
    """The sensor delivers nothing."""


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorStuck(SensorWindow):
    """The sensor repeats its last good sample."""


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorGarbage(SensorWindow):
    """The sensor delivers values unrelated to the truth (seeded, uniform over its range)."""


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorIntermittent(SensorWindow):
    """Each sample is lost with ``drop_probability`` (seeded)."""

    drop_probability: float = 0.5


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorSlow(SensorWindow):
    """Only every ``rate_divisor``-th sample is delivered."""

    rate_divisor: int = 10


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorDelayed(SensorWindow):
    """Samples arrive ``extra_latency_us`` later than usual."""

    extra_latency_us: int = 500_000


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorBiasStep:
    """A constant added to the sensor's vector output (or scalar, first component) from start_us."""

    sensor: SensorId
    start_us: int
    bias: Vec3


@dataclass(frozen=True, slots=True, kw_only=True)
class RotorThrustLoss:
    """Rotor ``rotor_index`` delivers only (1 − fraction) of its thrust from start_us on."""

    rotor_index: int
    fraction: float  # 0..1
    start_us: int


Fault = SensorWindow | SensorBiasStep | RotorThrustLoss
