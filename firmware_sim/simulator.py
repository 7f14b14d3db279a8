"""The simulated vehicle as the runtime drives it: physics, rotors, ground, wind, sensors.

One object per run. The runtime advances it one physics period at a time and polls each
sensor on its own schedule, all in integer-µs simulated time::

    sim = Simulator(profile, wind=WindConfig(...), faults=(...), seed=7)
    for each tick t (multiples of sim.physics_period_us):
        for sid due at t:  sample = sim.poll(sid, t)   # state at t; None if nothing delivered
        ...
        sim.step_physics(t, ActuatorCommand(...))      # truth t → t + period

A sample carries the ``t_us`` it was polled (measured) at and measures the current state, so
poll a tick's sensors *before* stepping that tick: then ``sample.t_us == sim.t_us``.

Ground contact (flat ground at NED z = 0, the home altitude): the vehicle starts resting on
it when ``initial_pos_ned_m[2] == 0``. While resting it is held (velocity and rates zero,
attitude level at its yaw) until the net vertical force points up — thrust exceeds weight —
then it lifts off (``LIFTOFF``). A step that ends below the ground ends in contact: position
clamped to the surface, velocity and rates set to zero, attitude levelled — a perfectly
inelastic contact, so it never adds energy — and a ``TOUCHDOWN`` event with the impact speed,
followed by ``HARD_IMPACT`` if that speed exceeds ``ground.hard_impact_speed_m_s`` or the
vehicle arrives tilted beyond ``ground.tip_over_tilt_deg`` (it would tip over).

Randomness: ``SeedSequence(seed).spawn`` gives one generator per source (``sensors.SEED_SLOTS``).

The world may change while running (the daemon's ``SIM_*`` parameters and failure injection):
``set_wind`` replaces the wind from the current instant, ``add_fault`` / ``clear_sensor_faults``
/ ``set_rotor_loss`` change faults, ``set_noise_scale`` the sensors' noise — each acts from
the simulator's current ``t_us`` on, between two physics steps.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Sequence

import numpy as np

from firmware_sim.bus import (
    ActuatorCommand,
    FixKind,
    GroundEvent,
    GroundEventKind,
    RotorThrustLoss,
    SensorBiasStep,
    SensorDelayed,
    SensorId,
    SensorIntermittent,
    SensorSample,
    SensorSlow,
    SensorStatus,
    SensorWindow,
    TrueState,
)
from firmware_sim.environment import WindConfig, WindModel
from firmware_sim.profile import VehicleProfile
from firmware_sim.rigid_body import make_physics, make_state
from firmware_sim.rotations import Quat, Vec3, quat_from_euler, quat_normalize
from firmware_sim.rotors import RotorBank
from firmware_sim.sensors import SEED_SLOTS, SensorBus
from qsconfig.positional import positional_builder

# TrueState positionally (qsconfig.positional): the metrics and telemetry read it at 50-100 Hz
_true_state = positional_builder(TrueState)


class Simulator:
    """Facade over the plant and the sensor bus (see the module docstring)."""

    def __init__(
        self,
        profile: VehicleProfile,
        wind: WindConfig | None = None,
        faults: Sequence[object] = (),
        seed: int | None = None,
        physics_hz: int = 1000,
        initial_pos_ned_m: Vec3 = (0.0, 0.0, 0.0),
        initial_yaw_rad: float = 0.0,
        *,
        position_source: FixKind | None = None,
        initial_vel_ned_m_s: Vec3 = (0.0, 0.0, 0.0),
        initial_rotor_thrust_n: Sequence[float] | None = None,
        initial_q_ned_frd: Quat | None = None,
        initial_rate_frd_rad_s: Vec3 = (0.0, 0.0, 0.0),
    ) -> None:
        """``initial_q_ned_frd`` (if given) replaces ``initial_yaw_rad``; a start on the ground
        is levelled at its yaw whatever attitude is given."""
        if physics_hz <= 0 or 1_000_000 % physics_hz:
            raise ValueError(f"physics_hz must divide 1e6 exactly, got {physics_hz}")
        if initial_pos_ned_m[2] > 0.0 and profile.ground.enabled:
            raise ValueError("initial_pos_ned_m: z > 0 is below the ground")
        self.profile = profile
        self.seed = profile.seed if seed is None else int(seed)
        self.physics_period_us = 1_000_000 // physics_hz
        self._dt_s = self.physics_period_us * 1e-6
        seeds = dict(zip(SEED_SLOTS, np.random.SeedSequence(self.seed).spawn(len(SEED_SLOTS))))
        self.wind_config = WindConfig() if wind is None else wind
        self._wind_rng = np.random.default_rng(seeds["wind"])
        self._wind = WindModel(self.wind_config, self._wind_rng)
        d = profile.drag
        self._rotors = RotorBank(profile.rotors, self._dt_s, initial_rotor_thrust_n)
        # one compiled call per airborne step: motors + RK4 + the accelerometer's truth
        # (the kernels' source is the airframe's structure; its constants are the arguments)
        k, self._k, self._kr = make_physics(
            profile.mass_kg, profile.inertia_kg_m2, profile.gravity_m_s2, d.linear_frd_n_s_m,
            d.quadratic_frd_n_s2_m2, d.angular_frd_n_m_s_rad, self._rotors.kernel_source,
            self._rotors.kernel_constants)
        self._physics, self._rotor_step = k["physics_step"], k["rotor_step"]
        self._rk4, self._specific_force = k["rk4_step"], k["specific_force"]
        self._n_rotors = self._rotors.n
        self._wind_at = self._wind.wind_ned
        self._g = profile.gravity_m_s2
        self._inv_m = 1.0 / profile.mass_kg
        self._ground = profile.ground.enabled
        self._hard_speed = profile.ground.hard_impact_speed_m_s
        self._tip_cos = math.cos(profile.ground.tip_over_tilt_rad)
        q0 = (quat_from_euler(0.0, 0.0, initial_yaw_rad) if initial_q_ned_frd is None
              else quat_normalize(initial_q_ned_frd))
        self._state = make_state(initial_pos_ned_m, initial_vel_ned_m_s, q0, initial_rate_frd_rad_s)
        self._on_ground = self._ground and initial_pos_ned_m[2] == 0.0
        if self._on_ground:
            self._state = self._rest(self._state)
        self._t_us = 0
        self._thrust = sum(self._rotors.state)
        self._wind_now = self._wind.wind_ned(0)
        self._events: list[GroundEvent] = []
        _check_faults(faults, len(profile.rotors))
        self._rotor_faults = sorted((f for f in faults if isinstance(f, RotorThrustLoss)),
                                    key=lambda f: f.start_us)
        self.sensors = SensorBus(profile.sensors, position_source=position_source,
                                 physics_period_us=self.physics_period_us, seeds=seeds,
                                 faults=faults)
        self._truth: TrueState | None = None
        self._sf: Vec3 | None = None
        # The IMU samples the truth each step that ends on its raw grid (0: IMU disabled)
        self._imu_raw_us = self.sensors.imu_raw_period_us if profile.sensors.imu.enabled else 0
        self._imu_raw = self.sensors.imu_raw

    # ------------------------------------------------------------------ queries

    @property
    def t_us(self) -> int:
        return self._t_us

    @property
    def on_ground(self) -> bool:
        return self._on_ground

    @property
    def state(self) -> tuple[float, ...]:
        """The raw 13-float state (pos NED, vel NED, q_ned_frd, rate FRD)."""
        return self._state

    def sensor_period_us(self, sensor: SensorId) -> int:
        """The sensor's measurement period in µs (a multiple of the physics period); 0 if the
        profile disables it."""
        return self.sensors.period_us(sensor)

    @property
    def sensor_status(self) -> SensorStatus:
        return self.sensors.status(self._t_us)

    def specific_force_frd(self) -> Vec3:
        """What an ideal accelerometer reads now (includes the ground's support)."""
        sf = self._sf
        if sf is None:
            s = self._state
            if self._on_ground:
                # at rest: the ground carries the weight, f = Rᵀ (0, 0, −g)
                qw, qx, qy, qz = s[6], s[7], s[8], s[9]
                g = -self._g
                sf = (2.0 * (qx * qz - qw * qy) * g, 2.0 * (qy * qz + qw * qx) * g,
                      (1.0 - 2.0 * (qx * qx + qy * qy)) * g)
            else:
                sf = self._specific_force(s, self._thrust, *self._wind_now, self._k)
            self._sf = sf
        return sf

    @property
    def truth(self) -> TrueState:
        tr = self._truth
        if tr is None:
            s = self._state
            tr = _true_state(self._t_us, (s[0], s[1], s[2]), (s[3], s[4], s[5]), (s[6], s[7], s[8], s[9]),
                             (s[10], s[11], s[12]), self.specific_force_frd(),
                             self._rotors.delivered_thrust_n(), self._wind_now, self._on_ground)
            self._truth = tr
        return tr

    def drain_events(self) -> list[GroundEvent]:
        ev, self._events = self._events, []
        return ev

    # ------------------------------------------------------------------ stepping

    def poll(self, sensor: SensorId, t_us: int) -> SensorSample | None:
        """Measure ``sensor`` if it is due at ``t_us``; deliver what its latency releases."""
        return self.sensors.poll(sensor, t_us, self._state, self)

    def healthy_poller(self, sensor: SensorId) -> Callable[[int], SensorSample | None]:
        """``poll(sensor, t_us)``, returning None for a sample taken while the sensor is
        unhealthy (``sensor_unhealthy``): the runtime's per-sample task, bound once."""
        poll = self.sensors.healthy_poller(sensor)
        return lambda t_us: poll(t_us, self._state, self)

    def step_physics(self, t_us: int, cmd: ActuatorCommand) -> None:
        """Advance the truth from ``t_us`` to ``t_us + physics_period_us`` under ``cmd``."""
        self.step_thrusts(t_us, cmd.rotor_thrust_n)

    def step_thrusts(self, t_us: int, thrusts: Sequence[float]) -> None:
        """:meth:`step_physics` under the rotor thrusts commanded (N, rotor order), as the
        runtime's tick hands them over (no message per tick)."""
        if t_us != self._t_us:
            raise ValueError(f"step_physics(t_us={t_us}) but the simulator is at {self._t_us}")
        if len(thrusts) != self._n_rotors:
            raise ValueError(f"ActuatorCommand has {len(thrusts)} rotors, vehicle has {self._n_rotors}")
        if self._rotor_faults and self._rotor_faults[0].start_us <= t_us:
            self._apply_rotor_faults(t_us)
        if type(thrusts) is not tuple:  # the kernels take the rotors as a tuple
            thrusts = tuple(thrusts)
        wn, we, wd = self._wind_now = self._wind_at(t_us)
        t_next = t_us + self.physics_period_us
        bank = self._rotors
        sf = None
        if self._on_ground:
            bank.state, thrust, tx, ty, tz = self._rotor_step(bank.state, bank.loss, thrusts, self._kr)
            self._thrust = thrust
            if self._lifts_off(self._state, thrust):
                self._on_ground = False
                self._events.append(GroundEvent(t_us=t_us, kind=GroundEventKind.LIFTOFF,
                                                impact_speed_m_s=0.0))
                s = self._rk4(self._state, thrust, tx, ty, tz, wn, we, wd, self._dt_s, self._k)
                if s[2] > 0.0 and self._ground:
                    s = self._touchdown(s, t_next)
                self._state = s
            # (else: held by the ground, the state does not change)
        else:
            s, bank.state, thrust, sf = self._physics(self._state, bank.state, bank.loss, thrusts,
                                                      wn, we, wd, self._dt_s, self._k, self._kr)
            self._thrust = thrust
            if s[2] > 0.0 and self._ground:
                s = self._touchdown(s, t_next)
                sf = None  # resting now: the ground carries the weight
            self._state = s
        self._t_us = t_next
        self._truth = None
        self._sf = sf
        if self._imu_raw_us and not t_next % self._imu_raw_us:
            if sf is None:
                sf = self.specific_force_frd()
            self._imu_raw(t_next, self._state, sf)

    # ------------------------------------------------------------------ the world, live

    def set_wind(self, cfg: WindConfig) -> None:
        """Fly in ``cfg`` from now on; its gusts' ``start_s`` are absolute simulated times, and
        its turbulence starts anew from its stationary distribution (same generator, so a run
        with the same changes at the same instants repeats)."""
        self.wind_config = cfg
        self._wind = WindModel(cfg, self._wind_rng, start_us=self._t_us)
        self._wind_at = self._wind.wind_ned
        self._wind_now = self._wind_at(self._t_us)
        self._truth = None
        self._sf = None

    def add_fault(self, fault: object) -> None:
        """Add a fault (checked as the constructor checks them); it acts from its ``start_us``."""
        _check_faults((fault,), self._n_rotors)
        if isinstance(fault, RotorThrustLoss):
            self._rotor_faults = sorted([*self._rotor_faults, fault], key=lambda f: f.start_us)
        else:
            self.sensors.add_fault(fault)

    def clear_sensor_faults(self, sensor: SensorId) -> None:
        self.sensors.clear_faults(sensor, self._t_us)

    def set_rotor_loss(self, rotor_index: int, fraction: float) -> None:
        """Rotor ``rotor_index`` delivers (1 − fraction) of its thrust from now on; pending
        thrust-loss faults of that rotor are dropped."""
        if not 0 <= rotor_index < self._n_rotors:
            raise ValueError(f"rotor_index {rotor_index} out of range 0..{self._n_rotors - 1}")
        self._rotor_faults = [f for f in self._rotor_faults if f.rotor_index != rotor_index]
        self._rotors.set_thrust_loss(rotor_index, fraction)

    def set_noise_scale(self, k: float) -> None:
        self.sensors.set_noise_scale(k)

    def sensor_unhealthy(self, sensor: SensorId) -> bool:
        """Whether ``sensor`` is unhealthy now (``sensor_status``, without building it)."""
        return self.sensors.unhealthy(sensor, self._t_us)

    def _apply_rotor_faults(self, t_us: int) -> None:
        while self._rotor_faults and self._rotor_faults[0].start_us <= t_us:
            f = self._rotor_faults.pop(0)
            self._rotors.set_thrust_loss(f.rotor_index, f.fraction)

    # ------------------------------------------------------------------ ground

    def _lifts_off(self, s, thrust: float) -> bool:
        # vertical (NED down) acceleration of the free body at rest: g − R₂₂ T / m
        qx, qy = s[7], s[8]
        r22 = 1.0 - 2.0 * (qx * qx + qy * qy)
        return self._g - r22 * thrust * self._inv_m < 0.0

    def _rest(self, s) -> tuple[float, ...]:
        qw, qx, qy, qz = s[6], s[7], s[8], s[9]
        yaw = math.atan2(2.0 * (qw * qz + qx * qy), 1.0 - 2.0 * (qy * qy + qz * qz))
        return make_state((s[0], s[1], 0.0), (0.0, 0.0, 0.0), quat_from_euler(0.0, 0.0, yaw))

    def _touchdown(self, s, t_us: int) -> tuple[float, ...]:
        speed = math.sqrt(s[3] * s[3] + s[4] * s[4] + s[5] * s[5])
        self._on_ground = True
        self._events.append(GroundEvent(t_us=t_us, kind=GroundEventKind.TOUCHDOWN,
                                        impact_speed_m_s=speed))
        qx, qy = s[7], s[8]
        tilted = 1.0 - 2.0 * (qx * qx + qy * qy) < self._tip_cos  # cos(tilt) = R₂₂
        if speed > self._hard_speed or tilted:
            self._events.append(GroundEvent(t_us=t_us, kind=GroundEventKind.HARD_IMPACT,
                                            impact_speed_m_s=speed))
        return self._rest(s)


def _check_faults(faults: Sequence[object], n_rotors: int) -> None:
    """Refuse faults that could only fail later, mid-run (wrong type, index, fraction, window)."""
    for i, f in enumerate(faults):
        where = f"faults[{i}]"
        if isinstance(f, RotorThrustLoss):
            if not 0 <= f.rotor_index < n_rotors:
                raise ValueError(f"{where}: RotorThrustLoss.rotor_index {f.rotor_index} out of range "
                                 f"0..{n_rotors - 1}")
            if not 0.0 <= f.fraction <= 1.0:
                raise ValueError(f"{where}: RotorThrustLoss.fraction must be in [0, 1]")
        elif isinstance(f, SensorWindow):
            if f.end_us is not None and f.end_us <= f.start_us:
                raise ValueError(f"{where}: end_us must be after start_us")
            if isinstance(f, SensorIntermittent) and not 0.0 <= f.drop_probability <= 1.0:
                raise ValueError(f"{where}: drop_probability must be in [0, 1]")
            if isinstance(f, SensorSlow) and f.rate_divisor < 1:
                raise ValueError(f"{where}: rate_divisor must be >= 1")
            if isinstance(f, SensorDelayed) and f.extra_latency_us < 0:
                raise ValueError(f"{where}: extra_latency_us must be >= 0")
        elif not isinstance(f, SensorBiasStep):
            raise ValueError(f"{where}: not a fault: {f!r}")
