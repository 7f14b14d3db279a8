"""The embedded runtime: what runs in a tick, in which order, and bumpless engagement."""

from __future__ import annotations

import pytest

from firmware_sim.bus import SensorId
from firmware_sim.profile import load_vehicle_profile
from firmware_sim.simulator import Simulator
from mission.flat_reference import FlatReference
from quadsitl.control.base import ControlOutput, Setpoint, WrenchCommand
from quadsitl.estimation.estimator import Estimator, EstimatorConfig
from quadsitl.runtime.embedded import EmbeddedSim, Rates
from quadsitl.runtime.stack import FlightStack, UnknownControllerError
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile


class ConstantThrust:
    """A test controller: commands a fixed collective thrust and records its calls."""

    name = "const"

    def __init__(self, thrust_n: float) -> None:
        self.thrust_n = thrust_n
        self.engaged: list[tuple[int, float]] = []
        self.steps: list[int] = []

    def engage(self, t_us, est, thrust_n) -> None:
        self.engaged.append((t_us, thrust_n))

    def step(self, t_us, est, ref) -> ControlOutput:
        self.steps.append(t_us)
        return ControlOutput(wrench=WrenchCommand(thrust_n=self.thrust_n, torque_frd_n_m=(0.0, 0.0, 0.0)))


class Source:
    def __init__(self) -> None:
        self.controller = "const"
        self.armed = True

    def setpoint(self, t_us, est) -> Setpoint:
        return Setpoint(controller=self.controller, ref=FlatReference(pos_ned_m=(0.0, 0.0, -1.0)),
                        armed=self.armed)


def _build(thrust_n: float, **ctrls):
    profile = load_vehicle_profile("iris")
    model = vehicle_model_from_profile(profile)
    ctrl = ConstantThrust(thrust_n)
    stack = FlightStack(model, Estimator(EstimatorConfig(), (0.0, 0.0, 0.0), 0.0), {"const": ctrl, **ctrls})
    src = Source()
    es = EmbeddedSim(Simulator(profile, seed=1), stack, src, Rates())
    return es, ctrl, src, profile


def test_rates_of_controller_and_sensors_over_one_second() -> None:
    es, ctrl, _, _ = _build(0.0)
    samples: list[str] = []
    real = es.stack.estimator

    class Counting:  # stands in for the estimator, counting what reaches it
        def __getattr__(self, name):
            attr = getattr(real, name)
            if name.startswith("on_"):
                return lambda s: (samples.append(type(s).__name__), attr(s))
            return attr

    es.stack.estimator = Counting()
    es = EmbeddedSim(es.sim, es.stack, es.source, es.rates)  # its tasks bind the estimator when built
    es.run_until(1_000_000)
    assert len(ctrl.steps) == 500 and ctrl.steps[:3] == [0, 2000, 4000]
    imu_period = es.sim.sensor_period_us(SensorId.IMU)
    assert samples.count("ImuSample") == pytest.approx(1_000_000 // imu_period, abs=1)
    assert es.t_us == 1_000_000


def test_a_command_acts_from_the_tick_it_was_computed() -> None:
    # Given thrust well above the weight, the vehicle must leave the ground in the first
    # physics steps (lag permitting), not one controller period late.
    es, _, _, _ = _build(2.0 * 1.5 * 9.80665)
    es.run_until(200_000)
    assert es.truth.pos_ned_m[2] < -0.01


def test_engage_once_and_again_after_rearm() -> None:
    es, ctrl, src, _ = _build(10.0)
    es.run_until(10_000)
    assert len(ctrl.engaged) == 1 and ctrl.engaged[0] == (0, 0.0)
    src.armed = False
    es.run_until(20_000)
    assert es.stack.command.rotor_thrust_n == (0.0, 0.0, 0.0, 0.0)
    src.armed = True
    es.run_until(30_000)
    assert len(ctrl.engaged) == 2


def test_switching_controllers_engages_the_new_one_with_the_current_thrust() -> None:
    other = ConstantThrust(12.0)
    es, _, src, _ = _build(10.0, other=other)
    es.run_until(100_000)
    src.controller = "other"
    es.run_until(110_000)
    assert len(other.engaged) == 1
    assert other.engaged[0][1] == pytest.approx(10.0, rel=1e-6)  # what was commanded last


def test_unknown_controller_is_a_clear_error() -> None:
    es, _, src, _ = _build(10.0)
    src.controller = "nope"
    with pytest.raises(UnknownControllerError, match="nope"):
        es.run_until(10_000)


def test_observer_period_must_be_a_multiple_of_the_physics_step() -> None:
    es, _, _, _ = _build(0.0)
    with pytest.raises(ValueError):
        es.add_observer(1500, lambda e: None)
    seen: list[int] = []
    es.add_observer(20_000, lambda e: seen.append(e.t_us))
    es.run_until(100_000)
    assert seen == [0, 20_000, 40_000, 60_000, 80_000]


def test_run_until_ticks_exactly_as_repeated_step() -> None:
    # run_until walks the scheduler's table in its own loop; it must be the same as step(),
    # also when a task adds a task mid-run (the table changes under the loop).
    def trace(use_run_until: bool):
        es, ctrl, _, _ = _build(2.0 * 1.5 * 9.80665)
        seen: list[tuple[str, int]] = []

        def late(e) -> None:
            seen.append(("late", e.t_us))

        def first(e) -> None:
            seen.append(("first", e.t_us))
            if e.t_us == 30_000:
                e.add_observer(7_000, late)

        es.add_observer(10_000, first)
        if use_run_until:
            es.run_until(50_000)
            # an observer asks to stop at 100 ms: that tick completes, then the run returns
            es.add_observer(1_000, lambda e: e.request_stop() if e.t_us >= 100_000 else None)
            es.run_until(123_000)
        else:
            while es.t_us < 101_000:
                es.step()
        return seen, ctrl.steps, es.t_us, es.truth

    assert trace(True) == trace(False)
    seen, steps, t_us, _ = trace(True)
    assert t_us == 101_000 and len(steps) == 51
    assert [t for n, t in seen if n == "late"] == [35_000, 42_000, 49_000, 56_000, 63_000, 70_000,
                                                   77_000, 84_000, 91_000, 98_000]


def test_the_pid_flies_through_step_wrench_and_its_output_is_built_when_read() -> None:
    # The stack takes the PID's wrench as floats; the ControlOutput telemetry reads is the one
    # `step` returns for the same inputs, built once per step and only when read.
    from quadsitl.control import pid

    profile = load_vehicle_profile("iris")
    model = vehicle_model_from_profile(profile)
    flying, twin = pid.make(model, {}, 0.002), pid.make(model, {}, 0.002)
    calls: list[str] = []
    built = flying.last_output
    flying.last_output = lambda: (calls.append("built"), built())[1]
    stack = FlightStack(model, Estimator(EstimatorConfig(), (0.0, 0.0, 0.0), 0.0), {"pid": flying})
    src = Source()
    src.controller = "pid"
    es = EmbeddedSim(Simulator(profile, seed=1), stack, src, Rates())
    outputs = []
    for k in range(50):
        t = k * 2000
        es.run_until(t + 1000)  # the control tick at t has run
        if k == 0:
            twin.engage(t, stack.estimate, 0.0)  # as the stack engaged the flying one
        expected = twin.step(t, stack.estimate, FlatReference(pos_ned_m=(0.0, 0.0, -1.0)))
        if k % 10 == 0:
            outputs.append((stack.output, expected))
            assert stack.output is outputs[-1][0]  # built once per step
    assert calls == ["built"] * 5
    assert all(got == want for got, want in outputs)
    assert es.stack.command.rotor_thrust_n == stack.allocator.allocate(expected.wrench)
