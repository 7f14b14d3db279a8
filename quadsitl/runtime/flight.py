"""A headless flight of one scenario in lockstep: build the sim and the stack, fly, score.

This is what ``quadsitl fly`` runs, and what scenario tests call in-process. Metrics are
computed on the true state at a fixed 100 Hz, from the scenario's ``metrics_after_s`` on.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from firmware_sim.bus import GroundEventKind
from firmware_sim.simulator import Simulator
from mission.flat_reference import FlatReference, Trajectory
from quadsitl.control.base import Controller, Setpoint, setpoint_of
from quadsitl.control.model import VehicleModel
from quadsitl.control.registry import RefKind, make_controller, resolve_controller
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.estimation.estimator import Estimator, EstimatorConfig
from quadsitl.metrics import PathMetrics, PositionErrorAccumulator, crash_reason
from quadsitl.runtime.clock import Stopwatch
from quadsitl.runtime.embedded import EmbeddedSim, Rates
from quadsitl.runtime.stack import FlightStack
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile
from quadsitl.scenario import Scenario, from_controller_profile, with_source

METRICS_PERIOD_US = 10_000  # 100 Hz


class TrajectorySource:
    """Setpoints from a time-parameterised reference, for one controller."""

    def __init__(self, controller: str, trajectory: Trajectory) -> None:
        self.controller = controller
        self.trajectory = trajectory
        self._last: Setpoint | None = None
        self._last_t_us = -1  # when ``_last`` was sampled

    def setpoint(self, t_us: int, est: StateEstimate) -> Setpoint:
        ref = self.trajectory.sample(t_us * 1e-6)
        self._last_t_us = t_us
        last = self._last
        if last is not None and last.ref is ref:  # a constant reference: reuse the setpoint
            return last
        self._last = last = setpoint_of(self.controller, ref, True)
        return last

    def reference_at(self, t_us: int) -> FlatReference:
        """The trajectory at ``t_us``: the control tick's own sample when it was taken at
        ``t_us`` (the metrics observer runs after control in the same tick), else sampled."""
        last = self._last
        if last is not None and self._last_t_us == t_us:
            return last.ref  # type: ignore[return-value]
        return self.trajectory.sample(t_us * 1e-6)


class PathSource:
    """Setpoints for path following: the path reference carries its own motion profile."""

    def __init__(self, controller: str, path_ref: object) -> None:
        self.controller = controller
        self._sp = Setpoint(controller=controller, ref=path_ref)

    def setpoint(self, t_us: int, est: StateEstimate) -> Setpoint:
        return self._sp


@dataclass
class Flight:
    scenario: Scenario
    controller: str
    seed: int
    model: VehicleModel
    es: EmbeddedSim
    trajectory: Trajectory | None
    path_ref: object | None
    crashed: bool = False
    crash_reason: str = ""
    metrics: dict[str, Any] = field(default_factory=dict)


def build_controller(name: str, model: VehicleModel, cfg: dict, controller_hz: float) -> Controller:
    return make_controller(name, model, cfg, 1.0 / controller_hz)


def build_flight(
    scenario: Scenario, *, controller: str | None = None, seed: int | None = None
) -> Flight:
    """Build the flight of ``scenario`` (``controller`` overrides the file's, ``seed`` its seed).

    Raises ``ReferenceMismatch`` (a ValueError) for a controller that cannot fly the
    scenario's reference, and a ``SchemaError`` naming the scenario's file for a reference
    or gains it refuses.
    """
    return with_source(Path(scenario.source), lambda: _build_flight(scenario, controller, seed))


def _build_flight(scenario: Scenario, controller: str | None, seed: int | None) -> Flight:
    kind = RefKind.PATH if scenario.is_path else RefKind.TRAJECTORY
    name = scenario.controller
    if controller is not None:
        try:
            name = resolve_controller(controller, kind)
        except ValueError as exc:
            raise type(exc)(f"--controller {controller}: {exc}") from None
    seed = scenario.seed if seed is None else seed
    model = vehicle_model_from_profile(scenario.vehicle, scenario.model_error)
    # A flight that starts in the air starts in hover: rotors spun up to carry the weight,
    # and the stack's last command equal to that, so the first engagement is bumpless.
    airborne = scenario.start_pos_ned_m[2] < 0.0
    n_rotors = len(scenario.vehicle.rotors)
    hover = (scenario.vehicle.hover_thrust_per_rotor_n,) * n_rotors if airborne else None
    sim = Simulator(
        scenario.vehicle,
        wind=scenario.wind,
        faults=scenario.faults,
        seed=seed,
        physics_hz=round(scenario.rates.physics_hz),
        initial_pos_ned_m=scenario.start_pos_ned_m,
        initial_yaw_rad=scenario.start_yaw_rad,
        initial_rotor_thrust_n=hover,
    )
    # A scenario's controller_profile belongs to the scenario's controller; an override
    # flies the other controller with that one's defaults.
    cfg = dict(scenario.controller_profile) if name == scenario.controller else {}
    ctrl = from_controller_profile(scenario, lambda: build_controller(name, model, cfg, scenario.rates.controller_hz))
    estimator = Estimator(
        EstimatorConfig(gravity_m_s2=scenario.vehicle.gravity_m_s2),
        scenario.start_pos_ned_m,
        scenario.start_yaw_rad,
    )
    stack = FlightStack(model, estimator, {name: ctrl}, initial_rotor_thrust_n=hover)
    trajectory = path_ref = None
    if scenario.is_path:
        from mission.paths import path_reference_from_spec

        path_ref = path_reference_from_spec(scenario.reference_spec)
        _check_engagement(name, ctrl, path_ref.path, scenario.start_pos_ned_m)
        source: Any = PathSource(name, path_ref)
    else:
        from mission.trajectory_specs import trajectory_from_spec

        trajectory = trajectory_from_spec(scenario.reference_spec)
        source = TrajectorySource(name, trajectory)
    rates = Rates(
        controller_hz=scenario.rates.controller_hz, estimator_hz=scenario.rates.estimator_hz
    )
    es = EmbeddedSim(sim, stack, source, rates)
    return Flight(
        scenario=scenario, controller=name, seed=seed, model=model, es=es,
        trajectory=trajectory, path_ref=path_ref,
    )


def _check_engagement(name: str, ctrl: Controller, path, start_pos_ned_m) -> None:
    """TFL engages only within ``engage_max_dist_m`` of its path, away from a centre of
    curvature; nothing brings a scenario's vehicle nearer, so a start outside that would hold
    the whole flight (status cannot_engage) and exit 0: refused before flight instead."""
    if name != "tfl":
        return  # the PID approaches a path first; GPI's governor joins a trajectory from anywhere
    from mission.paths import project
    from qsconfig import SchemaError

    cfg = ctrl.cfg  # type: ignore[attr-defined]  # TflConfig
    proj = project(path, start_pos_ned_m, tube_radius_m=cfg.tube_radius_m)
    why = proj.reason or (f"{proj.dist_m:.2f} m from the path (engage_max_dist_m {cfg.engage_max_dist_m:.2f} m)"
                          if proj.dist_m > cfg.engage_max_dist_m else "")
    if why:
        raise SchemaError("start.pos_ned_m", f"tfl cannot engage the path from the start: {why}")


def fly(
    flight: Flight,
    *,
    progress: Callable[[float], None] | None = None,
) -> dict[str, Any]:
    """Fly the scenario to its end (or a crash); return the metrics dictionary."""
    sc = flight.scenario
    es = flight.es
    pos_acc = PositionErrorAccumulator(sc.metrics_after_s)
    path_acc = _path_metrics(flight)
    traj = flight.trajectory
    src = es.source
    reference_at: Callable[[int], FlatReference] = (
        src.reference_at if isinstance(src, TrajectorySource) and src.trajectory is traj
        else lambda t_us: traj.sample(t_us * 1e-6))  # type: ignore[union-attr]
    state = {"impact": 0.0}

    def observe(e: EmbeddedSim) -> None:
        t_s = e.t_us * 1e-6
        truth = e.truth
        for ev in e.drain_events():
            if ev.kind is GroundEventKind.HARD_IMPACT or ev.kind is GroundEventKind.TOUCHDOWN:
                state["impact"] = max(state["impact"], ev.impact_speed_m_s)
        if traj is not None:
            ref: FlatReference = reference_at(e.t_us)
            pos_acc.add(t_s, truth.pos_ned_m, ref.pos_ned_m)
        if path_acc is not None:
            path_acc.add(t_s, truth, flight.path_ref)
        reason = crash_reason(sc.crash, truth.q_ned_frd, state["impact"], truth.pos_ned_m)
        if reason is not None:
            flight.crashed = True
            flight.crash_reason = reason
            e.request_stop()

    es.add_observer(METRICS_PERIOD_US, observe)
    end_us = round(sc.duration_s * 1e6)
    chunk_us = 1_000_000
    watch = Stopwatch()
    while es.t_us < end_us and not flight.crashed:
        es.run_until(min(end_us, es.t_us + chunk_us))
        if progress is not None:
            progress(es.t_us / end_us)
    wall_s = watch.elapsed_s()
    sim_s = es.t_us * 1e-6
    metrics: dict[str, Any] = {
        "scenario": sc.name,
        "controller": flight.controller,
        "seed": flight.seed,
        "sim_s": sim_s,
        "wall_s": wall_s,
        "real_time_factor": sim_s / wall_s if wall_s > 0 else math.inf,
        "crashed": flight.crashed,
        "crash_reason": flight.crash_reason or None,
        "metrics_after_s": sc.metrics_after_s,
    }
    if traj is not None:
        s = pos_acc.summary()
        metrics.update(
            rms_pos_err_m=s.rms_pos_err_m,
            max_pos_err_m=s.max_pos_err_m,
            final_pos_err_m=s.final_pos_err_m,
        )
    if path_acc is not None:
        pm = path_acc.summary()
        metrics.update(pm)
        # A path has no clock: the position error is the distance to the path.
        metrics.update(
            rms_pos_err_m=pm["rms_transverse_err_m"],
            max_pos_err_m=pm["max_transverse_err_m"],
            final_pos_err_m=pm["final_transverse_err_m"],
        )
    truth = es.truth
    metrics["final_pos_ned_m"] = list(truth.pos_ned_m)
    metrics["status"] = es.last_output.status.value
    flight.metrics = metrics
    return metrics


def _path_metrics(flight: Flight) -> Any:
    if flight.path_ref is None:
        return None
    return PathMetrics(after_s=flight.scenario.metrics_after_s)
