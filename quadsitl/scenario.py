"""Scenario files: one headless flight, fully specified (vehicle, controller, reference,
wind, faults, duration, seed), loaded into typed dataclasses with key-path errors.

```yaml
name: hover
vehicle: iris                      # builtin profile name, or a path relative to this file
vehicle_overrides:                 # deep-merged into the profile before validation;
  rotors: {time_constant_s: 0.02}  #   a mapping given for a list applies to every element
sensor_noise: true                 # false: every noise, bias walk and drift of the profile is 0
controller: paper                  # pid | gpi | tfl | paper (default: gpi for a trajectory,
                                   #   tfl for a path); gpi cannot fly a path, tfl a trajectory
controller_profile: {}             # the controller's own config (mapping or file path)
model_error: {mass_scale: 1.01, inertia_scale: 1.1, arm_scale: 1.0}  # what the stack believes
start: {pos_ned_m: [0, 0, 0], yaw_deg: 0}
reference: {kind: hover, pos_ned_m: [0, 0, -2]}   # see mission.trajectory_specs / mission.paths
wind: {steady_ned_m_s: [0, 0, 0], gusts: [], dryden: null}
faults: [{kind: rotor_thrust_loss, rotor_index: 0, fraction: 0.2, start_s: 5}]
duration_s: 20
seed: 1
metrics_after_s: 5
rates: {physics_hz: 1000, controller_hz: 500, estimator_hz: 250}
crash: {max_impact_speed_m_s: 3.0, max_tilt_deg: 90, box_side_m: 100}
```
Angles in files are degrees (``_deg``); they become radians here, once.
"""

from __future__ import annotations

import copy
import dataclasses
import functools
import math
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from firmware_sim.bus import (
    Fault,
    RotorThrustLoss,
    SensorBiasStep,
    SensorDelayed,
    SensorDropout,
    SensorGarbage,
    SensorId,
    SensorIntermittent,
    SensorSlow,
    SensorStuck,
)
from firmware_sim.environment import WindConfig
from firmware_sim.profile import BUILTIN_PROFILES, VehicleProfile, builtin_profile_path, vehicle_profile_from_mapping
from firmware_sim.rotations import Vec3
from qsconfig import SchemaError, from_mapping, load_yaml
from quadsitl.control.registry import RefKind, resolve_controller
from quadsitl.metrics import CrashLimits


@dataclass(frozen=True, slots=True, kw_only=True)
class ModelError:
    """Scale factors from the true vehicle to the controller's model of it."""

    mass_scale: float = 1.0
    inertia_scale: float = 1.0
    arm_scale: float = 1.0

    def __post_init__(self) -> None:
        for name in ("mass_scale", "inertia_scale", "arm_scale"):
            if not 0.2 <= getattr(self, name) <= 5.0:
                raise ValueError(f"{name}: must be in [0.2, 5]")


@dataclass(frozen=True, slots=True, kw_only=True)
class StartSpec:
    pos_ned_m: Vec3 = (0.0, 0.0, 0.0)
    yaw_deg: float = 0.0

    def __post_init__(self) -> None:
        if self.pos_ned_m[2] > 0.0:
            raise ValueError("pos_ned_m: z must be ≤ 0 (the ground is z = 0, NED down)")


@dataclass(frozen=True, slots=True, kw_only=True)
class RatesSpec:
    physics_hz: float = 1000.0
    controller_hz: float = 500.0
    estimator_hz: float = 250.0


@dataclass(frozen=True, slots=True, kw_only=True)
class CrashSpec:
    max_impact_speed_m_s: float = 3.0
    max_tilt_deg: float = 90.0
    box_side_m: float = 100.0


@dataclass(frozen=True, slots=True, kw_only=True)
class ScenarioFile:
    """The file as written (validated shape); ``Scenario`` is the resolved form."""

    name: str = ""
    vehicle: str = "iris"
    vehicle_overrides: dict = field(default_factory=dict)
    sensor_noise: bool = True
    controller: str = "paper"
    controller_profile: dict | str = field(default_factory=dict)
    model_error: ModelError = field(default_factory=ModelError)
    start: StartSpec = field(default_factory=StartSpec)
    reference: dict = field(default_factory=dict)
    wind: dict = field(default_factory=dict)
    faults: tuple[dict, ...] = ()
    duration_s: float = 10.0
    seed: int | None = None
    metrics_after_s: float = 0.0
    rates: RatesSpec = field(default_factory=RatesSpec)
    crash: CrashSpec = field(default_factory=CrashSpec)

    def __post_init__(self) -> None:
        if not 0.0 < self.duration_s <= 24 * 3600:
            raise ValueError("duration_s: must be in (0, 86400]")
        if self.metrics_after_s < 0.0:
            raise ValueError("metrics_after_s: must be ≥ 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class Scenario:
    name: str
    source: str  # file it came from
    vehicle: VehicleProfile
    controller: str  # the controller that flies it (pid, gpi or tfl; "paper" is resolved)
    controller_profile: Mapping[str, Any]
    model_error: ModelError
    start_pos_ned_m: Vec3
    start_yaw_rad: float
    reference_spec: Mapping[str, Any]
    wind: WindConfig
    faults: tuple[Fault, ...]
    duration_s: float
    seed: int
    metrics_after_s: float
    rates: RatesSpec
    crash: CrashLimits
    controller_profile_source: str = ""  # the file controller_profile came from; "": the scenario

    @property
    def is_path(self) -> bool:
        return self.reference_spec.get("kind") == "path"


# --------------------------------------------------------------------------- helpers


def deep_merge(base: Any, override: Any) -> Any:
    """``override`` merged into a copy of ``base``; a mapping over a list applies to each item."""
    if isinstance(base, Mapping) and isinstance(override, Mapping):
        out = dict(base)
        for k, v in override.items():
            out[k] = deep_merge(base[k], v) if k in base else copy.deepcopy(v)
        return out
    if isinstance(base, list) and isinstance(override, Mapping):
        return [deep_merge(item, override) for item in base]
    return copy.deepcopy(override)


_NOISE_WORDS = ("noise", "random_walk", "drift", "dropout")


def _without_noise(obj: Any) -> Any:
    """Zero every noise, bias-walk, drift and dropout field of a sensor config tree."""
    if not dataclasses.is_dataclass(obj):
        return obj
    changes = {}
    for f in dataclasses.fields(obj):
        if not f.init:
            continue
        value = getattr(obj, f.name)
        if any(w in f.name for w in _NOISE_WORDS) and isinstance(value, float):
            changes[f.name] = 0.0
        elif dataclasses.is_dataclass(value):
            changes[f.name] = _without_noise(value)
    return dataclasses.replace(obj, **changes)


@functools.lru_cache(maxsize=16)
def _profile_file(path: str, mtime_ns: int) -> tuple[Mapping[str, Any], VehicleProfile | SchemaError]:
    """A profile file's ``vehicle`` mapping and the profile it validates to (or why it does
    not, alone), once per file version: a campaign resolves thousands of scenarios on one
    profile. Never mutated."""
    data = load_yaml(path)
    if not isinstance(data, Mapping) or "vehicle" not in data:
        raise SchemaError("vehicle", "profile file has no top-level 'vehicle' key", source=path)
    try:
        return data["vehicle"], vehicle_profile_from_mapping(data["vehicle"], "vehicle", source=path)
    except SchemaError as exc:  # the scenario's overrides may complete it
        return data["vehicle"], exc


def _key_parts(key_path: str) -> list[str | int]:
    """``a.b[2].c`` → ``["a", "b", 2, "c"]``."""
    parts: list[str | int] = []
    for word in key_path.split("."):
        name, *indices = word.split("[")
        if name:
            parts.append(name)
        parts.extend(int(i.rstrip("]")) for i in indices)
    return parts


def _override_key(key_path: str, reason: str, overrides: Mapping[str, Any]) -> tuple[str, str]:
    """Where in ``vehicle_overrides`` the value behind a merged profile's error was written.

    Follows the error's key path (below ``vehicle``) through the overrides as far as they go;
    a mapping given for a list applies to every element, so the index is not theirs. An error
    a ``__post_init__`` raises on an object names its field first (``mass_kg: must be > 0``):
    that field joins the key path. Returns the key path and the reason.
    """
    parts = _key_parts(key_path)[1:]
    field_name = reason.split(":", 1)[0]
    node: Any = overrides
    out = "vehicle_overrides"
    for i, part in enumerate(parts + [field_name]):
        if isinstance(part, int) and isinstance(node, list) and part < len(node):
            node, out = node[part], f"{out}[{part}]"
        elif isinstance(part, int) and isinstance(node, Mapping):
            continue
        elif isinstance(part, str) and isinstance(node, Mapping) and part in node:
            node, out = node[part], f"{out}.{part}"
            if i == len(parts):  # the field the reason names
                return out, reason.split(":", 1)[1].strip()
        else:
            break
    return out, reason


def _profile_of(name_or_path: str, base_dir: Path) -> tuple[Path, Mapping[str, Any], VehicleProfile | SchemaError]:
    if name_or_path in BUILTIN_PROFILES:
        p = builtin_profile_path(name_or_path)
    else:
        p = (base_dir / name_or_path).resolve()
    try:
        mtime_ns = p.stat().st_mtime_ns
    except OSError:
        mtime_ns = -1  # load_yaml reports the missing file
    return (p, *_profile_file(str(p), mtime_ns))


def _load_profile_mapping(name_or_path: str, base_dir: Path) -> tuple[Any, str]:
    """A copy of the profile's ``vehicle`` mapping, and the file it came from."""
    p, data, _ = _profile_of(name_or_path, base_dir)
    return copy.deepcopy(data), str(p)


def _vehicle(name_or_path: str, overrides: Mapping[str, Any], base_dir: Path) -> VehicleProfile:
    """The scenario's vehicle: the profile file, with the scenario's overrides merged in.

    The profile is validated alone too, so an error is blamed on the file that holds the
    value: an error of a profile that is wrong alone names the profile; one the overrides
    bring into a valid profile names the scenario (``vehicle_overrides.mass_kg``). A profile
    the overrides complete is flown.
    """
    p, data, profile = _profile_of(name_or_path, base_dir)
    if not overrides:
        if isinstance(profile, SchemaError):
            raise profile
        return profile
    try:
        return vehicle_profile_from_mapping(deep_merge(data, overrides), "vehicle")
    except SchemaError as exc:
        if isinstance(profile, SchemaError):
            raise profile from None
        key, reason = _override_key(exc.key_path, exc.reason, overrides)
        raise SchemaError(key, f"{reason} (overriding {p})") from None


def _seconds_to_us(t_s: float, path: str) -> int:
    if not math.isfinite(t_s) or t_s < 0:
        raise SchemaError(path, "must be a finite time ≥ 0")
    return round(t_s * 1e6)


@dataclass(frozen=True, slots=True, kw_only=True)
class _FaultSpec:
    kind: str
    sensor: SensorId | None = None
    start_s: float = 0.0
    end_s: float | None = None
    bias: Vec3 = (0.0, 0.0, 0.0)
    rotor_index: int = 0
    fraction: float = 0.0
    drop_probability: float = 0.5  # sensor_intermittent
    rate_divisor: int = 10  # sensor_slow
    extra_latency_s: float = 0.5  # sensor_delayed


FAULT_KINDS = ("sensor_dropout", "sensor_stuck", "sensor_bias_step", "sensor_garbage",
               "sensor_intermittent", "sensor_slow", "sensor_delayed", "rotor_thrust_loss")


def _fault(data: Any, path: str, n_rotors: int) -> Fault:
    spec = from_mapping(_FaultSpec, data, path)
    start = _seconds_to_us(spec.start_s, f"{path}.start_s")
    end = None if spec.end_s is None else _seconds_to_us(spec.end_s, f"{path}.end_s")
    if end is not None and end <= start:
        raise SchemaError(f"{path}.end_s", "must be after start_s")
    if spec.kind == "rotor_thrust_loss":
        if not 0 <= spec.rotor_index < n_rotors:
            raise SchemaError(f"{path}.rotor_index", f"must be in [0, {n_rotors - 1}]")
        if not 0.0 <= spec.fraction <= 1.0:
            raise SchemaError(f"{path}.fraction", "must be in [0, 1]")
        return RotorThrustLoss(rotor_index=spec.rotor_index, fraction=spec.fraction, start_us=start)
    if spec.sensor is None:
        raise SchemaError(f"{path}.sensor", "is required for a sensor fault")
    if spec.kind == "sensor_dropout":
        return SensorDropout(sensor=spec.sensor, start_us=start, end_us=end)
    if spec.kind == "sensor_stuck":
        return SensorStuck(sensor=spec.sensor, start_us=start, end_us=end)
    if spec.kind == "sensor_bias_step":
        return SensorBiasStep(sensor=spec.sensor, start_us=start, bias=spec.bias)
    if spec.kind == "sensor_garbage":
        return SensorGarbage(sensor=spec.sensor, start_us=start, end_us=end)
    if spec.kind == "sensor_intermittent":
        if not 0.0 <= spec.drop_probability <= 1.0:
            raise SchemaError(f"{path}.drop_probability", "must be in [0, 1]")
        return SensorIntermittent(sensor=spec.sensor, start_us=start, end_us=end,
                                  drop_probability=spec.drop_probability)
    if spec.kind == "sensor_slow":
        if spec.rate_divisor < 1:
            raise SchemaError(f"{path}.rate_divisor", "must be >= 1")
        return SensorSlow(sensor=spec.sensor, start_us=start, end_us=end, rate_divisor=spec.rate_divisor)
    if spec.kind == "sensor_delayed":
        extra = _seconds_to_us(spec.extra_latency_s, f"{path}.extra_latency_s")
        return SensorDelayed(sensor=spec.sensor, start_us=start, end_us=end, extra_latency_us=extra)
    raise SchemaError(f"{path}.kind", "must be one of " + ", ".join(f"'{k}'" for k in FAULT_KINDS))


def wind_from_mapping(data: Any, path: str = "wind") -> WindConfig:
    """A scenario's (or world file's) ``wind`` section."""
    return from_mapping(WindConfig, data, path)


def faults_from_list(data: Any, n_rotors: int, path: str = "faults") -> tuple[Fault, ...]:
    """A scenario's (or world file's) ``faults`` section, for a vehicle of ``n_rotors``."""
    return tuple(_fault(d, f"{path}[{i}]", n_rotors) for i, d in enumerate(data))


# --------------------------------------------------------------------------- loading


def load_scenario(path: str | Path) -> Scenario:
    """Load and validate a scenario file; every error is a SchemaError naming file and key."""
    p = Path(path)
    return scenario_from_mapping(load_yaml(p), p)


def scenario_from_mapping(data: Any, source: str | Path) -> Scenario:
    """Validate a scenario given as a mapping (what a file holds); relative profile paths
    resolve against ``source``'s directory, as for a file at ``source``."""
    p = Path(source)
    return with_source(p, lambda: _resolve(from_mapping(ScenarioFile, data, ""), p))


def with_source(p: Path, build: Callable[[], Any]) -> Any:
    """``build()``, with the file named in any SchemaError that does not name one yet."""
    try:
        return build()
    except SchemaError as exc:
        if exc.source:
            raise
        raise SchemaError(exc.key_path, exc.reason, source=str(p)) from None


def from_controller_profile(sc: Scenario, build: Callable[[], Any]) -> Any:
    """``build()`` (a controller from ``sc.controller_profile``); an error in a profile that
    came from its own file names that file and the key in it."""
    try:
        return build()
    except SchemaError as exc:
        if exc.source or not sc.controller_profile_source:
            raise
        key = exc.key_path.removeprefix("controller_profile").lstrip(".")
        raise SchemaError(key, exc.reason, source=sc.controller_profile_source) from None


def _resolve(f: ScenarioFile, p: Path) -> Scenario:
    base = p.resolve().parent
    vehicle = _vehicle(f.vehicle, f.vehicle_overrides, base)
    if not f.sensor_noise:
        vehicle = dataclasses.replace(vehicle, sensors=_without_noise(vehicle.sensors))
    ctrl_profile: Mapping[str, Any]
    ctrl_source = ""
    if isinstance(f.controller_profile, str):
        ctrl_source = str(base / f.controller_profile)
        loaded = load_yaml(ctrl_source)
        if not isinstance(loaded, Mapping):
            raise SchemaError("controller_profile", "file must hold a mapping")
        ctrl_profile = loaded
    else:
        ctrl_profile = f.controller_profile
    if "kind" not in f.reference:
        raise SchemaError("reference.kind", "is required")
    kind = RefKind.PATH if f.reference["kind"] == "path" else RefKind.TRAJECTORY
    try:
        controller = resolve_controller(f.controller, kind)
    except ValueError as exc:  # unknown, or it cannot fly this kind of reference
        raise SchemaError("controller", f"{exc} (reference.kind is {f.reference['kind']!r})") from None
    wind = wind_from_mapping(f.wind)
    faults = faults_from_list(f.faults, len(vehicle.rotors))
    return Scenario(
        name=f.name or p.stem,
        source=str(p),
        vehicle=vehicle,
        controller=controller,
        controller_profile=ctrl_profile,
        controller_profile_source=ctrl_source,
        model_error=f.model_error,
        start_pos_ned_m=f.start.pos_ned_m,
        start_yaw_rad=math.radians(f.start.yaw_deg),
        reference_spec=f.reference,
        wind=wind,
        faults=faults,
        duration_s=f.duration_s,
        seed=f.seed if f.seed is not None else vehicle.seed,
        metrics_after_s=f.metrics_after_s,
        rates=f.rates,
        crash=CrashLimits(
            max_impact_speed_m_s=f.crash.max_impact_speed_m_s,
            max_tilt_rad=math.radians(f.crash.max_tilt_deg),
            box_side_m=f.crash.box_side_m,
        ),
    )
