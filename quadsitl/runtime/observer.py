"""The daemon's 50 Hz observer of the embedded simulator: the commander's update, the view
telemetry reads, and what the vehicle says about its own flight.

Every ``OBSERVER_PERIOD_US`` of simulated time the ``EmbeddedSim`` calls ``Observer.observe``,
which
- installs the controllers whose gains changed while armed, once disarmed (no gain change in
  flight), and ticks the simulated world's ``SIM_*`` ramps;
- updates the commander (mode, arming, failsafes, mission) with the estimate and sensors, and
  ground contact from ``estimation.land_detector`` (never the simulator's truth);
- refreshes ``VehicleState``, the ``VehicleView`` the telemetry streams sample;
- announces (STATUSTEXT) each controller engagement, a tracking error above ``QS_TRACK_WARN``
  for a second, and hard impacts.

Gain ``PARAM_SET``s come here too (``on_param``): checked by building the controller now.
Parameters the vehicle changed itself collect in ``announce``, for the daemon to send as
``PARAM_VALUE``.
"""

from __future__ import annotations

import logging
import math

from firmware_sim.bus import FixKind, GroundEventKind
from mission.flat_reference import FlatReference
from mission.geo import GeoPoint
from quadsitl.commander.commander import Commander
from quadsitl.commander.state import Severity
from quadsitl.control.model import VehicleModel
from quadsitl.estimation.land_detector import LandDetector, LandDetectorConfig
from quadsitl.params import CONTROLLER_GAINS, ParamError, ParamTable
from quadsitl.runtime.sim_params import SimWorld
from quadsitl.runtime.wiring import build_controller

log = logging.getLogger("quadsitl.daemon")

OBSERVER_PERIOD_US = 20_000  # commander update + telemetry view, 50 Hz of simulated time


class VehicleState:
    """The VehicleView telemetry reads, refreshed by the 50 Hz observer."""

    def __init__(self, commander: Commander, home: GeoPoint) -> None:
        self.commander = commander
        self.home = home
        self.t_us = 0
        self.estimate = None
        self.target: FlatReference | None = None
        self.sensor_status = None
        self.on_ground = True
        self.tracking_error_m = 0.0
        self.controller: str | None = None  # flying now (stack.active while armed)
        self.load = 0.0
        self.deadline_misses = 0  # SYS_STATUS errors_count1
        self.recent_lateness_ms = 0.0  # SYS_STATUS errors_count2
        self.recent_chunk_cpu_ms = 0.0  # SYS_STATUS errors_count3


class Observer:
    def __init__(self, es, commander: Commander, params: ParamTable, model: VehicleModel,
                 fix_kind: FixKind, sim_world: SimWorld, home: GeoPoint) -> None:
        self.es = es
        self.commander = commander
        self.params = params
        self.model = model
        self.land_detector = LandDetector(LandDetectorConfig(hover_thrust_n=model.mass_kg * model.gravity_m_s2))
        self.fix_kind = fix_kind
        self.sim_world = sim_world
        self.view = VehicleState(commander, home)
        self.announce: list[str] = []  # parameters the vehicle changed itself (PARAM_VALUE)
        self._pending_rebuild: set[str] = set()
        self._engagements_told = 0
        self._trk_since_us: int | None = None
        self._trk_warned = False

    def on_param(self, name: str, value: float) -> None:
        """A gain is checked by building its controller now (``ParamError`` refuses the value,
        with the controller's reason); the new instance flies at once when disarmed, after
        disarming when armed (no gain change in flight)."""
        if self.sim_world.handles(name):
            self.sim_world.on_param(name, value)  # the simulated world, from this instant
        gain = CONTROLLER_GAINS.get(name)
        if gain is not None:
            ctrl = gain[0]
            try:
                built = build_controller(self.params, ctrl, self.model, self.fix_kind,
                                         1.0 / self.es.rates.controller_hz)
            except ParamError as exc:
                raise ParamError(name, exc.reason) from None
            if self.commander.armed:
                self._pending_rebuild.add(ctrl)
                self.commander.say(Severity.NOTICE, f"{name}: applies to {ctrl} after disarming")
            else:
                self._install(ctrl, built)

    def _check_tracking(self, t_us: int, err_m: float) -> None:
        """STATUSTEXT when the tracking error stays above QS_TRACK_WARN for a second."""
        limit = self.params.get("QS_TRACK_WARN")
        if not self.commander.flying or err_m <= limit:
            self._trk_since_us = None
            if err_m <= 0.5 * limit:
                self._trk_warned = False
            return
        if self._trk_since_us is None:
            self._trk_since_us = t_us
        elif not self._trk_warned and t_us - self._trk_since_us >= 1_000_000:
            self._trk_warned = True
            ctrl = self.es.stack.active or "?"
            self.commander.say(Severity.WARNING, f"Tracking error {err_m:.1f} m > {limit:g} m ({ctrl})")

    def _install(self, ctrl: str, controller) -> None:
        stack = self.es.stack
        stack.controllers[ctrl] = controller
        if stack.active == ctrl:
            stack.active = None  # engage the new instance bumplessly on its next step

    def _report_controller(self) -> None:
        """Whatever engages is announced (STATUSTEXT; NAMED_VALUE_INT CTRL follows the view)."""
        stack = self.es.stack
        active = stack.active
        self.view.controller = active
        if active is not None and stack.engagements != self._engagements_told:
            from quadsitl.control.registry import REGISTRY  # here, not per observation: an import costs

            self._engagements_told = stack.engagements
            self.commander.say(Severity.INFO, f"Controller {active}: {REGISTRY[active].title}")

    def observe(self, es) -> None:
        if self._pending_rebuild and not self.commander.armed:
            dt_s = 1.0 / es.rates.controller_hz
            for ctrl in sorted(self._pending_rebuild):
                # checked when set; built again from the parameters as they are now
                try:
                    self._install(ctrl, build_controller(self.params, ctrl, self.model, self.fix_kind, dt_s))
                except ParamError as exc:  # cannot happen: the same table built when it was set
                    self.commander.say(Severity.CRITICAL, f"{exc}; {ctrl} keeps its previous gains")
            self._pending_rebuild.clear()
        self.announce += self.sim_world.tick(es.t_us)
        self._report_controller()
        est = es.estimate
        out = es.last_output
        thrust = out.wrench.thrust_n if self.commander.flying else 0.0
        # ground contact from the estimate and the commanded thrust, never the simulator's truth
        on_ground = self.land_detector.update(es.t_us, est, thrust, self.commander.flying)
        sensor_status = es.sensor_status  # built by the simulator on each read: read once
        try:
            self.commander.update(es.t_us, est, on_ground, sensor_status, thrust)
        except Exception as exc:
            log.exception("commander update failed")
            self.commander.fault(es.t_us, f"{type(exc).__name__}: {exc}")
        v = self.view
        v.t_us = es.t_us
        v.estimate = est
        v.sensor_status = sensor_status
        v.on_ground = on_ground
        target = out.target
        if target is None and self.commander.flying:
            target = self.commander.reference(es.t_us)
        v.target = target
        if target is not None and est is not None:
            v.tracking_error_m = math.dist(target.pos_ned_m, est.pos_ned_m)
        self._check_tracking(es.t_us, v.tracking_error_m)
        for ev in es.drain_events():
            if ev.kind is GroundEventKind.HARD_IMPACT:
                self.commander.say(Severity.CRITICAL, f"Hard impact at {ev.impact_speed_m_s:.1f} m/s")
