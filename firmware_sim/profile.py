"""Vehicle profiles: YAML → typed, validated, frozen dataclasses (via ``qsconfig``).

A profile file has one top-level key, ``vehicle:``; errors name the key path below it
(``vehicle.rotors[2].max_thrust_n: must be > 0``). Angles in files may be given in degrees
(``max_tilt_deg``); they are converted to radians once, here (``max_tilt_rad``).

Frames and units: body FRD, SI. The inertia tensor is the full 3×3 about the centre of mass
in FRD. Drag acts on the air-relative velocity expressed in FRD, per body axis:
``F_i = −(linear_i + quadratic_i · |v_i|) · v_i``.

This module also holds the sensor configurations (noise densities, rates, latencies) that the
profile carries; ``firmware_sim.sensors`` implements them.

Everything the flight stack's ``VehicleModel`` needs is here: ``mass_kg``, ``inertia_kg_m2``,
``gravity_m_s2``, per rotor ``pos_frd_m``, ``yaw_torque_sign``, ``torque_per_thrust_m``,
``min_thrust_n``, ``max_thrust_n``, ``time_constant_s``, and ``max_tilt_rad``.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from firmware_sim.bus import FixKind
from firmware_sim.rotations import Mat3, Vec3
from firmware_sim.rotors import LayoutSpec, RotorSpec
from qsconfig import SchemaError, from_mapping, load_yaml

PROFILE_DIR = Path(__file__).resolve().parent / "profiles"
BUILTIN_PROFILES: tuple[str, ...] = ("tfl-paper", "iris")

ZERO3: Vec3 = (0.0, 0.0, 0.0)


def _nonneg(name: str, *values: float) -> None:
    if any(not v >= 0.0 for v in values):
        raise ValueError(f"{name}: must be >= 0")


def _positive(name: str, value: float) -> None:
    if not value > 0.0:
        raise ValueError(f"{name}: must be > 0")


# --------------------------------------------------------------------------- sensors


@dataclass(frozen=True, slots=True, kw_only=True)
class ImuConfig:
    """Gyro + accelerometer. Densities are continuous-time; σ per sample = density·√rate.

    ``rate_hz`` is the sampling rate; ``output_rate_hz`` (None: the same) the rate samples are
    delivered at, each the mean of the raw samples since the previous one — the delta angle
    and delta velocity over the output period, as PX4 integrates its IMU (IMU_INTEG_RATE).
    The noise of a delivered sample is that of the mean: σ = density·√output_rate.
    """

    enabled: bool = True
    rate_hz: float = 1000.0
    output_rate_hz: float | None = None
    latency_s: float = 0.0
    gyro_noise_density_rad_s_rthz: float = 0.00018665
    gyro_bias_random_walk_rad_s2_rthz: float = 3.8785e-05
    gyro_initial_bias_rad_s: Vec3 = ZERO3
    accel_noise_density_m_s2_rthz: float = 0.00186
    accel_bias_random_walk_m_s3_rthz: float = 0.006
    accel_initial_bias_m_s2: Vec3 = ZERO3

    def __post_init__(self) -> None:
        _positive("rate_hz", self.rate_hz)
        if self.output_rate_hz is not None:
            _positive("output_rate_hz", self.output_rate_hz)
            ratio = self.rate_hz / self.output_rate_hz
            if ratio < 1.0 - 1e-9 or abs(ratio - round(ratio)) > 1e-9:
                raise ValueError(f"output_rate_hz ({self.output_rate_hz:g}) must divide rate_hz "
                                 f"({self.rate_hz:g}) a whole number of times")
        _nonneg("latency_s", self.latency_s)
        _nonneg("noise densities and random walks", self.gyro_noise_density_rad_s_rthz,
                self.gyro_bias_random_walk_rad_s2_rthz, self.accel_noise_density_m_s2_rthz,
                self.accel_bias_random_walk_m_s3_rthz)


@dataclass(frozen=True, slots=True, kw_only=True)
class PositionFixConfig:
    """A GPS-like or motion-capture-like position fix: white noise per sample (1-σ)."""

    kind: FixKind
    enabled: bool = True
    rate_hz: float = 10.0
    latency_s: float = 0.1
    pos_noise_std_m: float = 0.5  # horizontal, per axis
    pos_noise_std_vertical_m: float | None = None  # None: same as horizontal
    vel_noise_std_m_s: float = 0.1  # ignored for sources without velocity
    has_velocity: bool = True
    dropout_probability: float = 0.0  # each sample independently lost with this probability

    def __post_init__(self) -> None:
        _positive("rate_hz", self.rate_hz)
        _nonneg("latency_s", self.latency_s)
        _nonneg("noise", self.pos_noise_std_m, self.vel_noise_std_m_s)
        if self.pos_noise_std_vertical_m is not None:
            _nonneg("pos_noise_std_vertical_m", self.pos_noise_std_vertical_m)
        if not 0.0 <= self.dropout_probability < 1.0:
            raise ValueError("dropout_probability: must be in [0, 1)")

    @property
    def vertical_std_m(self) -> float:
        v = self.pos_noise_std_vertical_m
        return self.pos_noise_std_m if v is None else v


@dataclass(frozen=True, slots=True, kw_only=True)
class BaroConfig:
    """Barometric altitude (ISA), white noise plus a random-walk drift, in metres."""

    enabled: bool = True
    rate_hz: float = 50.0
    latency_s: float = 0.0
    alt_noise_std_m: float = 0.1
    drift_random_walk_m_rts: float = 0.0  # m/√s
    home_pressure_pa: float = 101325.0
    temperature_c: float = 15.0

    def __post_init__(self) -> None:
        _positive("rate_hz", self.rate_hz)
        _nonneg("latency_s", self.latency_s)
        _nonneg("noise", self.alt_noise_std_m, self.drift_random_walk_m_rts)
        _positive("home_pressure_pa", self.home_pressure_pa)


@dataclass(frozen=True, slots=True, kw_only=True)
class MagConfig:
    """Magnetometer: field in FRD with white noise, plus the heading it implies."""

    enabled: bool = True
    rate_hz: float = 100.0
    latency_s: float = 0.0
    heading_noise_std_rad: float = 0.01
    field_noise_std_gauss: float = 0.004
    earth_field_ned_gauss: Vec3 = (0.21, 0.0, 0.43)  # declination 0: heading = yaw

    def __post_init__(self) -> None:
        _positive("rate_hz", self.rate_hz)
        _nonneg("latency_s", self.latency_s)
        _nonneg("noise", self.heading_noise_std_rad, self.field_noise_std_gauss)


@dataclass(frozen=True, slots=True, kw_only=True)
class SensorsConfig:
    imu: ImuConfig = field(default_factory=ImuConfig)
    gps: PositionFixConfig = field(default_factory=lambda: PositionFixConfig(kind=FixKind.GPS))
    mocap: PositionFixConfig = field(default_factory=lambda: PositionFixConfig(
        kind=FixKind.MOCAP, rate_hz=100.0, latency_s=0.01, pos_noise_std_m=0.001,
        has_velocity=False))
    position_source: FixKind = FixKind.GPS  # which of gps/mocap drives SensorId.POSITION
    baro: BaroConfig = field(default_factory=BaroConfig)
    mag: MagConfig = field(default_factory=MagConfig)

    def __post_init__(self) -> None:
        if self.gps.kind is not FixKind.GPS:
            raise ValueError("gps.kind: must be 'gps'")
        if self.mocap.kind is not FixKind.MOCAP:
            raise ValueError("mocap.kind: must be 'mocap'")

    def position(self, source: FixKind | None = None) -> PositionFixConfig:
        src = self.position_source if source is None else source
        return self.gps if src is FixKind.GPS else self.mocap


# --------------------------------------------------------------------------- airframe


@dataclass(frozen=True, slots=True, kw_only=True)
class DragConfig:
    """Body drag on the air-relative velocity, per FRD axis; plus angular damping."""

    linear_frd_n_s_m: Vec3 = ZERO3
    quadratic_frd_n_s2_m2: Vec3 = ZERO3
    angular_frd_n_m_s_rad: Vec3 = ZERO3

    def __post_init__(self) -> None:
        _nonneg("drag coefficients", *self.linear_frd_n_s_m, *self.quadratic_frd_n_s2_m2,
                *self.angular_frd_n_m_s_rad)


@dataclass(frozen=True, slots=True, kw_only=True)
class GroundConfig:
    """Flat ground at NED z = 0 (home). Contact is inelastic: it never adds energy."""

    enabled: bool = True
    hard_impact_speed_m_s: float = 2.0  # touchdown faster than this → HARD_IMPACT
    tip_over_tilt_deg: float = 60.0  # touchdown tilted beyond this → HARD_IMPACT (tips over)
    tip_over_tilt_rad: float = field(init=False)

    def __post_init__(self) -> None:
        _positive("hard_impact_speed_m_s", self.hard_impact_speed_m_s)
        if not 0.0 < self.tip_over_tilt_deg <= 180.0:
            raise ValueError("tip_over_tilt_deg: must be in (0, 180]")
        object.__setattr__(self, "tip_over_tilt_rad", math.radians(self.tip_over_tilt_deg))


@dataclass(frozen=True, slots=True, kw_only=True)
class VehicleProfile:
    """What the simulator flies. Give either ``rotors`` (a table) or ``layout`` (generated)."""

    name: str
    mass_kg: float
    inertia_kg_m2: Mat3
    source: str = ""  # where the numbers come from
    gravity_m_s2: float = 9.80665
    rotors: tuple[RotorSpec, ...] = ()
    layout: LayoutSpec | None = None
    max_tilt_deg: float = 35.0
    drag: DragConfig = field(default_factory=DragConfig)
    ground: GroundConfig = field(default_factory=GroundConfig)
    sensors: SensorsConfig = field(default_factory=SensorsConfig)
    seed: int = 0  # default seed when the scenario gives none
    max_tilt_rad: float = field(init=False)
    arm_length_m: float = field(init=False)  # largest horizontal rotor distance

    def __post_init__(self) -> None:
        _positive("mass_kg", self.mass_kg)
        _positive("gravity_m_s2", self.gravity_m_s2)
        if self.layout is not None and self.rotors and self.rotors != self.layout.rotors():
            raise ValueError("give either rotors or layout, not both")
        rotors = self.layout.rotors() if self.layout is not None else self.rotors
        if len(rotors) < 3:
            raise ValueError("rotors: need at least 3 rotors (or a layout)")
        object.__setattr__(self, "rotors", tuple(rotors))
        _check_inertia(self.inertia_kg_m2)
        if not 0.0 < self.max_tilt_deg < 90.0:
            raise ValueError("max_tilt_deg: must be in (0, 90)")
        object.__setattr__(self, "max_tilt_rad", math.radians(self.max_tilt_deg))
        object.__setattr__(self, "arm_length_m", max(math.hypot(r.pos_frd_m[0], r.pos_frd_m[1])
                                                     for r in rotors))
        if sum(r.max_thrust_n for r in rotors) <= self.mass_kg * self.gravity_m_s2:
            raise ValueError("rotors: total max thrust must exceed the weight")

    @property
    def weight_n(self) -> float:
        return self.mass_kg * self.gravity_m_s2

    @property
    def hover_thrust_per_rotor_n(self) -> float:
        return self.weight_n / len(self.rotors)


def _check_inertia(j: Mat3) -> None:
    a = np.array(j, dtype=float)
    if not np.allclose(a, a.T, rtol=0.0, atol=1e-12 * max(1.0, float(np.abs(a).max()))):
        raise ValueError("inertia_kg_m2: must be symmetric")
    ev = np.linalg.eigvalsh(a)
    if not ev.min() > 0.0:
        raise ValueError("inertia_kg_m2: must be positive definite")
    # principal moments of a real body satisfy the triangle inequality
    if ev[0] + ev[1] < ev[2] * (1.0 - 1e-9):
        raise ValueError("inertia_kg_m2: principal moments violate the triangle inequality")


def builtin_profile_path(name: str) -> Path:
    """Path of a shipped profile (``BUILTIN_PROFILES``)."""
    if name not in BUILTIN_PROFILES:
        raise SchemaError("", f"unknown builtin profile {name!r} (have: {', '.join(BUILTIN_PROFILES)})")
    return PROFILE_DIR / f"{name}.yaml"


def vehicle_profile_from_mapping(data: Any, path: str = "vehicle",
                                 source: str | None = None) -> VehicleProfile:
    """Build a profile from an already-parsed mapping (e.g. embedded in a scenario)."""
    try:
        return from_mapping(VehicleProfile, data, path)
    except SchemaError as exc:
        raise SchemaError(exc.key_path, exc.reason, source=source) from None


def load_vehicle_profile(path_or_builtin_name: str | Path) -> VehicleProfile:
    """Load a profile file, or a builtin by name (``"tfl-paper"``, ``"iris"``)."""
    if isinstance(path_or_builtin_name, str) and path_or_builtin_name in BUILTIN_PROFILES:
        p = builtin_profile_path(path_or_builtin_name)
    else:
        p = Path(path_or_builtin_name)
    data = load_yaml(p)
    if not isinstance(data, Mapping) or "vehicle" not in data:
        raise SchemaError("vehicle", "is required (a profile file has one top-level key, vehicle)",
                          source=str(p))
    extra = sorted(k for k in data if k != "vehicle")
    if extra:
        raise SchemaError(str(extra[0]), "unknown key (allowed: vehicle)", source=str(p))
    return vehicle_profile_from_mapping(data["vehicle"], "vehicle", source=str(p))
