"""The flight stack of one vehicle: estimator, controllers and allocation, wired in order.

Pure and synchronous (no clock, no I/O): the embedded runtime and the daemon call it from
their tick. It owns which controller is active and makes every switch bumpless: a controller
is engaged on its first step and whenever the selected one changes or the vehicle is
re-armed, with the collective thrust currently commanded.

Per tick the wrench goes from the controller to the allocation as plain floats where the
controller offers ``step_wrench`` (and ``last_output``); its ``ControlOutput`` message is
built only when something reads :attr:`FlightStack.output` (telemetry, logging, at their
rates), once per step. Likewise the rotor thrusts go to the plant as a tuple
(:meth:`FlightStack.control_thrusts`); the ``ActuatorCommand`` message is built when read
(:attr:`FlightStack.command`).
"""

from __future__ import annotations

from collections.abc import Callable, Mapping

from firmware_sim.bus import ActuatorCommand, SensorId, SensorSample
from quadsitl.control.allocation import Allocator
from quadsitl.control.base import Controller, ControlOutput, Setpoint, WrenchCommand
from quadsitl.control.model import VehicleModel
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.estimation.estimator import Estimator

_IDLE_OUTPUT = ControlOutput(wrench=WrenchCommand(thrust_n=0.0, torque_frd_n_m=(0.0, 0.0, 0.0)))


class UnknownControllerError(KeyError):
    pass


class FlightStack:
    def __init__(
        self,
        model: VehicleModel,
        estimator: Estimator,
        controllers: Mapping[str, Controller],
        *,
        initial_rotor_thrust_n: tuple[float, ...] | None = None,
    ) -> None:
        self.model = model
        self.estimator = estimator
        self.controllers = dict(controllers)
        self.allocator = Allocator(model)
        self._n_rotors = len(model.rotors)
        self.active: str | None = None  # the controller flying (None: rotors idle)
        self.engagements = 0  # counts every engagement, so an observer sees each switch
        self.estimate: StateEstimate | None = None
        self._output: ControlOutput | None = _IDLE_OUTPUT  # None: not built yet, from …
        self._output_of: Controller | None = None  # … the controller whose last step it is
        self.thrusts: tuple[float, ...] = initial_rotor_thrust_n or (0.0,) * self._n_rotors
        self._thrusts_t_us = 0  # when ``thrusts`` was commanded
        self._command: ActuatorCommand | None = None  # built from the two on first read

    # ---------------------------------------------------------------- estimation
    def sample_handler(self, sensor: SensorId) -> Callable[[SensorSample], None]:
        """The estimator's entry for ``sensor``'s samples: the runtime's per-sensor task binds
        it once (so a stand-in or wrapped entry goes in before the task is built)."""
        est = self.estimator
        handlers = {SensorId.IMU: est.on_imu, SensorId.POSITION: est.on_position, SensorId.BARO: est.on_baro,
                    SensorId.MAG: est.on_mag}
        return handlers[sensor]  # type: ignore[return-value]

    def update_estimate(self, t_us: int) -> StateEstimate:
        self.estimate = self.estimator.estimate(t_us)
        return self.estimate

    # ---------------------------------------------------------------- control
    def control(self, t_us: int, setpoint: Setpoint) -> ActuatorCommand:
        """One control step; the rotor command as a message (:meth:`control_thrusts`)."""
        self.control_thrusts(t_us, setpoint)
        return self.command

    def control_thrusts(self, t_us: int, setpoint: Setpoint) -> tuple[float, ...]:
        """One control step; the rotor thrusts commanded (N), as the plant takes them."""
        est = self.estimate
        if est is None:
            est = self.update_estimate(t_us)
        if not setpoint.armed:
            self.active = None
            self._output = _IDLE_OUTPUT
            return self._commanded(t_us, (0.0,) * self._n_rotors)
        ctrl = self.controllers.get(setpoint.controller)
        if ctrl is None:
            raise UnknownControllerError(
                f"controller {setpoint.controller!r} is not loaded "
                f"(loaded: {', '.join(sorted(self.controllers))})"
            )
        if self.active != setpoint.controller:
            ctrl.engage(t_us, est, sum(self.thrusts))
            self.active = setpoint.controller
            self.engagements += 1
        fast = getattr(ctrl, "step_wrench", None)
        if fast is not None:
            thrusts = self.allocator.allocate_floats(*fast(t_us, est, setpoint.ref))
            self._output, self._output_of = None, ctrl  # (a step that raised keeps the last)
        else:
            out = self._output = ctrl.step(t_us, est, setpoint.ref)
            thrusts = self.allocator.allocate(out.wrench)
        self.thrusts, self._thrusts_t_us, self._command = thrusts, t_us, None  # (_commanded, inline)
        return thrusts

    def _commanded(self, t_us: int, thrusts: tuple[float, ...]) -> tuple[float, ...]:
        self.thrusts, self._thrusts_t_us, self._command = thrusts, t_us, None
        return thrusts

    @property
    def command(self) -> ActuatorCommand:
        """The last rotor command as a message, built on first read."""
        cmd = self._command
        if cmd is None:
            cmd = self._command = ActuatorCommand(t_us=self._thrusts_t_us, rotor_thrust_n=self.thrusts)
        return cmd

    @property
    def output(self) -> ControlOutput:
        """The last control step's message (idle while disarmed), built on first read."""
        out = self._output
        if out is None:
            out = self._output = self._output_of.last_output()  # type: ignore[union-attr]
        return out
