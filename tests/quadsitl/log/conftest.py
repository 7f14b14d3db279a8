"""A synthetic flight for the logging tests: known states, known errors, no simulator.

The vehicle flies a circle of radius 2 m at 3 m altitude (NED down = −3) at 0.5 rad/s; the
true position sits 0.10 m outside the reference and 0.05 m behind it, so the transverse error
is 0.10 m and the along-track error −0.05 m exactly. The controller publishes TFL-named
signals with analytic values, so a reader can be checked against the formula.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, field

import pytest

from firmware_sim.bus import TrueState
from firmware_sim.rotations import quat_from_euler
from mission.flat_reference import FlatReference
from quadsitl.control.base import ControlOutput, ControlStatus, Setpoint, WrenchCommand
from quadsitl.estimation.estimate import StateEstimate

RADIUS_M = 2.0
OMEGA_RAD_S = 0.5
ALT_M = 3.0
TRANSVERSE_M = 0.10
ALONG_M = -0.05
EST_OFFSET_M = 0.01  # estimate − truth: north position, down velocity
EST_ROLL_RAD = 0.02  # estimate − truth: roll


@dataclass
class FakeRotor:
    pos_frd_m: tuple[float, float, float]
    yaw_torque_sign: int
    max_thrust_n: float = 8.0


@dataclass
class FakeModel:
    rotors: tuple[FakeRotor, ...] = (
        FakeRotor((0.3, 0.0, 0.0), 1),
        FakeRotor((0.0, 0.3, 0.0), -1),
        FakeRotor((-0.3, 0.0, 0.0), 1),
        FakeRotor((0.0, -0.3, 0.0), -1),
    )


def reference(t_s: float) -> FlatReference:
    a = OMEGA_RAD_S * t_s
    return FlatReference(
        pos_ned_m=(RADIUS_M * math.cos(a), RADIUS_M * math.sin(a), -ALT_M),
        vel_ned_m_s=(-RADIUS_M * OMEGA_RAD_S * math.sin(a), RADIUS_M * OMEGA_RAD_S * math.cos(a), 0.0),
        yaw_rad=0.1 * math.sin(t_s),
    )


def truth_pos(t_s: float) -> tuple[float, float, float]:
    a = OMEGA_RAD_S * t_s
    radial = (math.cos(a), math.sin(a), 0.0)
    tangent = (-math.sin(a), math.cos(a), 0.0)
    r = reference(t_s).pos_ned_m
    return tuple(r[i] + TRANSVERSE_M * radial[i] + ALONG_M * tangent[i] for i in range(3))


def signal_values(t_s: float) -> tuple[tuple[str, float], ...]:
    return (
        ("eta12_speed_m_s", 1.0 - 0.01 * t_s),
        ("eta12_ref_m_s", 1.0),
        ("eta21_yaw_rad", 0.1 * math.sin(t_s)),
        ("eta21_ref_rad", 0.1 * math.sin(t_s) + 0.01),
        ("xi_transverse_1_m", TRANSVERSE_M),
    )


@dataclass
class FakeEmbeddedSim:
    """The attributes of quadsitl.runtime.embedded.EmbeddedSim that loggers read."""

    t_us: int = 0
    dt_us: int = 1000
    observers: list[tuple[int, Callable]] = field(default_factory=list)
    controller: str = "tfl"

    def add_observer(self, period_us: int, fn: Callable) -> None:
        self.observers.append((period_us, fn))

    def run_until(self, t_end_us: int) -> None:
        while self.t_us < t_end_us:
            for period, fn in self.observers:
                if self.t_us % period == 0:
                    fn(self)
            self.t_us += self.dt_us

    @property
    def _t_s(self) -> float:
        return self.t_us * 1e-6

    @property
    def truth(self) -> TrueState:
        t = self._t_s
        return TrueState(
            t_us=self.t_us,
            pos_ned_m=truth_pos(t),
            vel_ned_m_s=reference(t).vel_ned_m_s,
            q_ned_frd=quat_from_euler(0.05, -0.02, 0.1 * math.sin(t)),
            rate_frd_rad_s=(0.0, 0.0, 0.0),
            specific_force_frd_m_s2=(0.0, 0.0, -9.81),
            rotor_thrust_n=(2.4 + 0.1 * math.sin(t), 2.5, 2.45, 2.5),
            wind_ned_m_s=(1.0, 0.5, 0.0),
            on_ground=self.t_us < 100_000,
        )

    @property
    def estimate(self) -> StateEstimate:
        tr = self.truth
        # off the truth by known amounts, so that a reader swapping the two is caught
        return StateEstimate(
            t_us=self.t_us,
            pos_ned_m=(tr.pos_ned_m[0] + EST_OFFSET_M, tr.pos_ned_m[1], tr.pos_ned_m[2]),
            vel_ned_m_s=(tr.vel_ned_m_s[0], tr.vel_ned_m_s[1], tr.vel_ned_m_s[2] + EST_OFFSET_M),
            q_ned_frd=quat_from_euler(0.05 + EST_ROLL_RAD, -0.02, 0.1 * math.sin(self._t_s)),
            rate_frd_rad_s=tr.rate_frd_rad_s,
            yaw_rad=0.1 * math.sin(self._t_s),
            pos_meas_ned_m=tr.pos_ned_m,
            pos_meas_t_us=self.t_us,
            heading_meas_rad=0.0,
            attitude_valid=True,
            position_valid=True,
        )

    @property
    def last_output(self) -> ControlOutput:
        t = self._t_s
        return ControlOutput(
            wrench=WrenchCommand(thrust_n=9.85, torque_frd_n_m=(0.0, 0.0, 0.0)),
            status=ControlStatus.SATURATED if 1.0 <= t < 1.2 else ControlStatus.OK,
            reason="rotor limit" if 1.0 <= t < 1.2 else "",
            target=reference(t),
            signals=signal_values(t),
        )

    @property
    def last_setpoint(self) -> Setpoint:
        return Setpoint(controller=self.controller, ref=reference(self._t_s))

    def drain_events(self) -> list:
        return []


@pytest.fixture
def fake_es() -> FakeEmbeddedSim:
    return FakeEmbeddedSim()


@pytest.fixture
def fake_model() -> FakeModel:
    return FakeModel()
