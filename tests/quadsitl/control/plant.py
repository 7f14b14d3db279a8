"""The project's simulator as the plant of closed-loop controller tests.

``firmware_sim.Simulator`` on a vehicle profile (rigid body in RK4 at 1 kHz, rotor lag up and
down, thrust limits, body drag, ground), driven through ``step``; its truth is handed to the
controller as a perfect estimate, so these tests judge the controller alone. A steady push is
made with the simulator's own means: wind (drag on the air-relative velocity) or rotors that
lose part of their thrust.
"""

from __future__ import annotations

import dataclasses
import math
from collections.abc import Mapping, Sequence
from pathlib import Path

import yaml

from firmware_sim.bus import ActuatorCommand
from firmware_sim.environment import WindConfig
from firmware_sim.profile import VehicleProfile, load_vehicle_profile
from firmware_sim.rotations import Vec3, quat_to_euler
from firmware_sim.simulator import Simulator
from quadsitl.control.model import VehicleModel
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.runtime.flight import Flight, build_flight
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile
from quadsitl.scenario import scenario_from_mapping

IRIS = load_vehicle_profile("iris")
EXAMPLES = Path(__file__).resolve().parents[3] / "mission" / "examples"


def example_flight(name: str, changes: Mapping[str, object], seconds: float) -> Flight:
    """The flight of ``mission/examples/NAME`` with ``changes`` (its top-level keys replaced),
    ``seconds`` long, built and not flown: for the tests that fly a controller both ways."""
    data = yaml.safe_load((EXAMPLES / name).read_text())
    data.update(changes, duration_s=seconds)
    return build_flight(scenario_from_mapping(data, EXAMPLES / name))


def model_of(profile: VehicleProfile) -> VehicleModel:
    """What a controller believes: the profile, exactly."""
    return vehicle_model_from_profile(profile)


def scaled(profile: VehicleProfile, *, mass: float = 1.0, inertia: float = 1.0,
           time_constant_s: float | None = None, drag: str = "all") -> VehicleProfile:
    """``profile`` heavier, of more inertia, with other (symmetric) rotor lags, or with less
    drag (``drag``: ``all``, ``linear`` only, or ``none``)."""
    rotors = profile.rotors
    if time_constant_s is not None:
        rotors = tuple(dataclasses.replace(r, time_constant_s=time_constant_s, time_constant_down_s=None)
                       for r in rotors)
    d = profile.drag
    if drag != "all":
        zero = (0.0, 0.0, 0.0)
        d = dataclasses.replace(d, quadratic_frd_n_s2_m2=zero,
                                linear_frd_n_s_m=d.linear_frd_n_s_m if drag == "linear" else zero,
                                angular_frd_n_m_s_rad=d.angular_frd_n_m_s_rad if drag == "linear" else zero)
    return dataclasses.replace(
        profile, mass_kg=profile.mass_kg * mass, rotors=rotors, layout=None, drag=d,
        inertia_kg_m2=tuple(tuple(inertia * v for v in row) for row in profile.inertia_kg_m2))


# Rotors without lag: exp(−dt/τ) is 0 at 1 kHz, so each rotor delivers its command at once
NO_LAG_S = 1e-6


def drag_force_n(profile: VehicleProfile, air_speed_m_s: float, axis: int) -> float:
    """The body drag at ``air_speed_m_s`` along one FRD axis (level flight: the NED axis)."""
    d = profile.drag
    return (d.linear_frd_n_s_m[axis] + d.quadratic_frd_n_s2_m2[axis] * abs(air_speed_m_s)) * air_speed_m_s


def wind_for_force(profile: VehicleProfile, force_n: float, axis: int) -> float:
    """The steady wind along ``axis`` whose drag pushes a level, still vehicle by ``force_n``."""
    d = profile.drag
    a, b = d.quadratic_frd_n_s2_m2[axis], d.linear_frd_n_s_m[axis]
    w = (-b + math.sqrt(b * b + 4.0 * a * abs(force_n))) / (2.0 * a) if a > 0.0 else abs(force_n) / b
    return math.copysign(w, force_n)


class Plant:
    def __init__(self, profile: VehicleProfile = IRIS, *, pos: Vec3 = (0.0, 0.0, -2.0),
                 q: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
                 vel: Vec3 = (0.0, 0.0, 0.0), w: Vec3 = (0.0, 0.0, 0.0), hover: bool = True) -> None:
        n = len(profile.rotors)
        self.profile = profile
        self.reset(pos, vel, q, w, (profile.weight_n / n,) * n if hover else None)

    def reset(self, pos: Vec3, vel: Vec3, q: tuple[float, float, float, float], w: Vec3,
              rotor_thrust_n: Sequence[float] | None) -> None:
        """Start again at t = 0 in this state (rotors at ``rotor_thrust_n``; None: idle)."""
        self.sim = Simulator(self.profile, initial_pos_ned_m=pos, initial_q_ned_frd=q,
                             initial_vel_ned_m_s=vel, initial_rate_frd_rad_s=w,
                             initial_rotor_thrust_n=rotor_thrust_n)
        self.t_us = 0

    def spin(self, rotor_thrust_n: Sequence[float]) -> None:
        """Before the first step: the rotors deliver ``rotor_thrust_n`` (another controller's)."""
        assert self.t_us == 0, "spin() sets the start, not a running flight"
        self.reset(self.pos, self.vel, self.q, self.w, rotor_thrust_n)

    # the truth
    @property
    def pos(self) -> Vec3:
        return self.sim.truth.pos_ned_m

    @property
    def vel(self) -> Vec3:
        return self.sim.truth.vel_ned_m_s

    @property
    def q(self) -> tuple[float, float, float, float]:
        return self.sim.truth.q_ned_frd

    @property
    def w(self) -> Vec3:
        return self.sim.truth.rate_frd_rad_s

    @property
    def rotor_thrust_n(self) -> tuple[float, ...]:
        """What the rotors deliver (lagged, limited)."""
        return self.sim.truth.rotor_thrust_n

    def step(self, cmd: Sequence[float]) -> None:
        """One physics period with rotor commands ``cmd`` (N)."""
        self.sim.step_physics(self.t_us, ActuatorCommand(t_us=self.t_us, rotor_thrust_n=tuple(cmd)))
        self.t_us += self.sim.physics_period_us

    def set_wind(self, steady_ned_m_s: Vec3) -> None:
        self.sim.set_wind(WindConfig(steady_ned_m_s=steady_ned_m_s))

    def set_thrust_loss(self, fraction: float) -> None:
        """Every rotor delivers (1 − fraction) of its thrust from now on."""
        for i in range(len(self.profile.rotors)):
            self.sim.set_rotor_loss(i, fraction)

    def estimate(self, t_us: int) -> StateEstimate:
        tr = self.sim.truth
        yaw = quat_to_euler(tr.q_ned_frd)[2]
        return StateEstimate(t_us=t_us, pos_ned_m=tr.pos_ned_m, vel_ned_m_s=tr.vel_ned_m_s,
                             q_ned_frd=tr.q_ned_frd, rate_frd_rad_s=tr.rate_frd_rad_s, yaw_rad=yaw,
                             pos_meas_ned_m=tr.pos_ned_m, pos_meas_t_us=t_us, heading_meas_rad=yaw,
                             attitude_valid=True, position_valid=True)
