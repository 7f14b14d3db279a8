"""What the daemon flies, built and wired: the simulator, the flight stack with every
controller of the registry (built from the gain parameters), the commander as the runtime's
setpoint source, and the ``EmbeddedSim`` that steps them in simulated time.

``build_vehicle`` is the daemon's composition of the vehicle; ``build_controller`` is also how
a gain ``PARAM_SET`` is checked (the controller built with the new value, or refused).
"""

from __future__ import annotations

import logging
from typing import TYPE_CHECKING

from firmware_sim.bus import FixKind
from quadsitl.commander.commander import Commander
from quadsitl.control.gpi import gps_profile
from quadsitl.control.model import VehicleModel
from quadsitl.params import CONTROLLER_GAINS, ParamError, ParamTable, controller_profile

if TYPE_CHECKING:
    from quadsitl.runtime.daemon import DaemonConfig

log = logging.getLogger("quadsitl.daemon")


class GuardedSource:
    """The commander as the runtime's SetpointSource, with a guard: an exception in guidance
    (a planner bug met by some mission) becomes a Hold, not a dead daemon."""

    def __init__(self, commander: Commander) -> None:
        self.commander = commander
        self.faults = 0

    def setpoint(self, t_us: int, est):
        try:
            return self.commander.setpoint(t_us, est)
        except Exception as exc:
            self.faults += 1
            log.exception("setpoint failed")
            self.commander.fault(t_us, f"{type(exc).__name__}: {exc}")
            return self.commander.setpoint(t_us, est)


def _warm_up(profile, source) -> None:
    """Fly a throwaway simulator for one step in the air, before "ready": the simulator
    compiles its flight kernels on first use (about a second), which must not happen as a
    stall of the paced loop at the first take-off."""
    from firmware_sim.bus import ActuatorCommand, SensorId
    from firmware_sim.simulator import Simulator

    warm = Simulator(profile, seed=0, position_source=source, initial_pos_ned_m=(0.0, 0.0, -10.0))
    dt = warm.physics_period_us
    n = len(profile.rotors)
    for k in range(3):
        warm.step_physics(k * dt, ActuatorCommand(t_us=k * dt, rotor_thrust_n=(1.0,) * n))
        for sensor in SensorId:
            warm.poll(sensor, (k + 1) * dt)
    _ = warm.truth


def vehicle_controller_profile(params: ParamTable, controller: str, fix: FixKind,
                               model: VehicleModel | None = None) -> dict:
    """A controller's profile on this vehicle: the gain parameters over a base for its sensors.

    On GPS-grade fixes GPI flies its ``gps`` profile (``control.gpi.gps_profile``: the
    estimated-state loop on the fused estimate, the model's drag fed forward); on motion
    capture its defaults, whose fix schedule starts on that same side until the fixes prove
    fast. TFL flies its ``gps`` preset on GPS (``control.tfl.PRESETS``: the disturbance
    observer held through a fix dropout), its defaults on motion capture.
    """
    cfg = controller_profile(params, controller)
    if controller == "gpi" and fix is FixKind.GPS:
        cfg = {**gps_profile(model), **cfg}
    elif controller == "tfl" and fix is FixKind.GPS:
        cfg = {"preset": "gps", **cfg}
    return cfg


def build_controller(params: ParamTable, name: str, model: VehicleModel, fix: FixKind, dt_s: float):
    """Controller ``name`` from the gain parameters; ``ParamError`` when it refuses them."""
    from quadsitl.control.registry import make_controller

    try:
        return make_controller(name, model, vehicle_controller_profile(params, name, fix, model), dt_s)
    except (ValueError, ArithmeticError, TypeError) as exc:  # SchemaError is a ValueError
        raise ParamError(name, f"{name} refuses the gains: {exc}") from None


def build_controllers(params: ParamTable, model: VehicleModel, fix: FixKind, dt_s: float):
    """Every controller of the registry, and the warnings of building them.

    A controller whose stored gains do not build gets its gain parameters back at their
    defaults (a warning says which), so the vehicle never lacks a controller it may be told
    to fly, and never flies other gains than its parameters say. The defaults must build:
    if they do not, that is a bug, and it stops the daemon at start-up.
    """
    from quadsitl.control.registry import CONTROLLER_NAMES

    controllers, warnings = {}, []
    for name in CONTROLLER_NAMES:
        try:
            controllers[name] = build_controller(params, name, model, fix, dt_s)
        except ParamError as exc:
            reset = [p for p, (ctrl, _) in CONTROLLER_GAINS.items()
                     if ctrl == name and params.get(p) != params.spec(p).default]
            for p in reset:
                params.set(p, params.spec(p).default)
            warnings.append(f"{exc.reason}; {', '.join(reset) or 'no gain parameter'} reset to default")
            controllers[name] = build_controller(params, name, model, fix, dt_s)
    return controllers, warnings


def build_vehicle(cfg: DaemonConfig, params: ParamTable):
    """Simulator, flight stack with every controller, commander, EmbeddedSim, warnings."""
    from firmware_sim.profile import load_vehicle_profile
    from firmware_sim.simulator import Simulator
    from quadsitl.estimation.estimator import Estimator, EstimatorConfig
    from quadsitl.runtime.embedded import EmbeddedSim, Rates
    from quadsitl.runtime.sim_params import SimWorld
    from quadsitl.runtime.stack import FlightStack
    from quadsitl.runtime.vehicle_model import vehicle_model_from_profile
    from quadsitl.world import World, load_world

    profile = load_vehicle_profile(cfg.profile)
    model = vehicle_model_from_profile(profile)
    source = None if cfg.position_source is None else FixKind(cfg.position_source)
    world = load_world(cfg.world, len(profile.rotors)) if cfg.world is not None else World()
    sim = Simulator(profile, wind=world.wind, faults=world.faults, seed=cfg.seed, position_source=source)
    sim_world = SimWorld(sim, params, world)
    fix = source if source is not None else profile.sensors.position_source
    _warm_up(profile, source)
    rates = Rates()
    controllers, warnings = build_controllers(params, model, fix, 1.0 / rates.controller_hz)
    estimator = Estimator(EstimatorConfig(), (0.0, 0.0, 0.0), 0.0)
    stack = FlightStack(model, estimator, controllers)
    commander = Commander(params, cfg.home, model=model)
    es = EmbeddedSim(sim, stack, GuardedSource(commander), rates)
    return es, commander, model, sim_world, warnings
