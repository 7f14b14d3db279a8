"""The embedded simulator wired to the flight stack, stepped one physics tick at a time.

One tick at simulated time ``t`` runs, in this order: the sensors due at ``t`` (sampled from
the true state at ``t``, delivered after their latency), the estimator (250 Hz), the
controller (500 Hz) with the setpoint its source gives for ``t``, the observers (telemetry,
logging, metrics, at their own decimated rates), and finally the physics from ``t`` to
``t + dt`` under the actuator command just computed — so a command computed at ``t`` acts
from ``t`` on, as a zero-order hold, and nothing reads the future.

Samples of a sensor the bus reports unhealthy (``SensorStatus``: dropped out, stuck, garbage,
intermittent) are not handed to the estimator — the sensor driver's health check rejects them,
as PX4's sensor checks take a failed sensor out of the estimator's inputs. A stuck or garbage
GPS thus becomes a position loss (and its failsafe), not a fix flown after.

Used by ``quadsitl fly`` (lockstep, in a plain loop) and by the daemon (paced, in chunks
between network awaits).
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from firmware_sim.bus import GroundEvent, SensorId, SensorStatus, TrueState
from firmware_sim.simulator import Simulator
from quadsitl.control.base import ControlOutput, Setpoint, SetpointSource
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.runtime.scheduler import Scheduler, period_us_from_hz
from quadsitl.runtime.stack import FlightStack


@dataclass(frozen=True, slots=True, kw_only=True)
class Rates:
    controller_hz: float = 500.0
    estimator_hz: float = 250.0

    def __post_init__(self) -> None:
        for name in ("controller_hz", "estimator_hz"):
            period_us_from_hz(getattr(self, name))  # raises ValueError with the reason


class EmbeddedSim:
    def __init__(
        self,
        sim: Simulator,
        stack: FlightStack,
        source: SetpointSource,
        rates: Rates = Rates(),
    ) -> None:
        self.sim = sim
        self.stack = stack
        self.source = source
        self.rates = rates
        self.t_us = 0
        self.dt_us = sim.physics_period_us
        self.last_setpoint: Setpoint | None = None
        self.stop_requested = False
        self._events: list[GroundEvent] = []
        self._thrusts = stack.thrusts  # the rotor command in force (a tuple, N)
        self._sched = Scheduler()
        self._table: tuple[tuple[Callable[[int], None], ...], ...] = ()
        self._table_version = -1
        self._sched.add("physics", self.dt_us, self._noop)  # the base tick; physics runs last
        for sensor in SensorId:
            period = sim.sensor_period_us(sensor)
            if period:
                self._sched.add(f"sensor:{sensor.value}", period, self._make_poll(sensor))
        self._sched.add("estimator", period_us_from_hz(rates.estimator_hz), self._estimate)
        self._sched.add("controller", period_us_from_hz(rates.controller_hz), self._control)
        for task in self._sched.tasks:
            if task.period_us % self.dt_us:
                raise ValueError(
                    f"task {task.name!r}: period {task.period_us} µs is not a multiple of the "
                    f"physics step {self.dt_us} µs"
                )
        stack.update_estimate(0)

    # ---------------------------------------------------------------- tasks
    @staticmethod
    def _noop(t_us: int) -> None:
        pass

    def _make_poll(self, sensor: SensorId) -> Callable[[int], None]:
        # bound once per sensor: its poll with the health check, and the estimator's entry
        # for that sensor's samples (no per-sample dispatch)
        poll = self.sim.healthy_poller(sensor)
        on_sample = self.stack.sample_handler(sensor)

        def task(t_us: int) -> None:
            sample = poll(t_us)
            if sample is not None:
                on_sample(sample)

        return task

    def _estimate(self, t_us: int) -> None:
        self.stack.update_estimate(t_us)

    def _control(self, t_us: int) -> None:
        est = self.stack.estimate
        sp = self.source.setpoint(t_us, est)
        self.last_setpoint = sp
        self._thrusts = self.stack.control_thrusts(t_us, sp)

    # ---------------------------------------------------------------- public
    def add_observer(self, period_us: int, fn: Callable[[EmbeddedSim], None]) -> None:
        """Call ``fn(self)`` every ``period_us`` of simulated time, after control, before physics."""
        if period_us <= 0 or period_us % self.dt_us:
            raise ValueError(f"observer period must be a positive multiple of {self.dt_us} µs")
        self._sched.add(f"observer:{len(self._sched.tasks)}", period_us, lambda _t: fn(self))

    def step(self) -> None:
        t = self.t_us
        self._sched.run(t)
        self.sim.step_thrusts(t, self._thrusts)
        self.t_us = t + self.dt_us

    def request_stop(self) -> None:
        """Make ``run_until`` return after the current tick (an observer saw a crash, say)."""
        self.stop_requested = True

    def run_until(self, t_end_us: int) -> None:
        """Step until ``t_us >= t_end_us``, or until ``request_stop()`` was called.

        The same ticks as repeated :meth:`step`, in a tighter loop: the scheduler's
        hyperperiod table is walked directly (re-read if a task adds a task), and the
        simulator's ``step_thrusts`` is looked up once per call.
        """
        sched = self._sched
        table = self._tick_table()
        if not table:
            step = self.step
            while self.t_us < t_end_us and not self.stop_requested:
                step()
            return
        version = sched.version
        tick = sched.tick_us
        n = len(table)
        adv = self.dt_us // tick
        dt = self.dt_us
        step_thrusts = self.sim.step_thrusts
        t = self.t_us
        k = (t // tick) % n
        while t < t_end_us:
            if self.stop_requested:
                break
            for fn in table[k]:
                fn(t)
            step_thrusts(t, self._thrusts)
            t += dt
            self.t_us = t
            k += adv
            if k >= n:
                k %= n
            if sched.version != version:  # a task added a task: continue on the new table
                self.run_until(t_end_us)
                return

    def _tick_table(self) -> tuple[tuple[Callable[[int], None], ...], ...]:
        """The scheduler's table without the physics placeholder (physics runs last, apart)."""
        sched = self._sched
        if self._table_version != sched.version:
            noop = self._noop
            self._table = tuple(tuple(fn for fn in due if fn is not noop) for due in sched.table())
            self._table_version = sched.version
        return self._table

    @property
    def truth(self) -> TrueState:
        return self.sim.truth

    @property
    def estimate(self) -> StateEstimate:
        return self.stack.estimate

    @property
    def last_output(self) -> ControlOutput:
        return self.stack.output

    @property
    def sensor_status(self) -> SensorStatus:
        return self.sim.sensor_status

    def drain_events(self) -> list[GroundEvent]:
        return self.sim.drain_events()
