"""What every controller takes and returns.

A controller is a small class owning only its own integrator state. Each step takes the
time, the state estimate and the reference, and returns the body wrench it wants; the
runtime turns the wrench into rotor thrusts through ``control.allocation``, so all
controllers share one allocation and one set of rotor limits.
"""

from __future__ import annotations

import enum
from dataclasses import dataclass, field
from typing import Protocol

from firmware_sim.rotations import Vec3
from mission.flat_reference import FlatReference
from qsconfig.positional import positional_builder
from quadsitl.estimation.estimate import StateEstimate


@dataclass(frozen=True, slots=True, kw_only=True)
class WrenchCommand:
    thrust_n: float  # collective thrust along body −z (up for a level vehicle), ≥ 0
    torque_frd_n_m: Vec3


class ControlStatus(enum.Enum):
    OK = "ok"
    SATURATED = "saturated"  # limits active; anti-windup engaged
    DEGRADED = "degraded"  # near a singularity, guard active
    CANNOT_ENGAGE = "cannot_engage"  # e.g. TFL too far from its path


@dataclass(frozen=True, slots=True, kw_only=True)
class ControlOutput:
    wrench: WrenchCommand
    status: ControlStatus = ControlStatus.OK
    reason: str = ""  # why the status is not OK, for STATUSTEXT
    # Position and yaw the controller is currently steering to, for POSITION_TARGET_LOCAL_NED
    # and the tracking-error telemetry.
    target: FlatReference | None = None
    # Internal signals for logging (GPI compensator outputs, TFL ξ, η, ...), as
    # (name, value) pairs; cheap to build, read only at the logging rate.
    signals: tuple[tuple[str, float], ...] = field(default=())


class Controller(Protocol):
    name: str

    def engage(self, t_us: int, est: StateEstimate, thrust_n: float) -> None:
        """Initialise internal state for a bumpless start at the current thrust."""

    def step(self, t_us: int, est: StateEstimate, ref: object) -> ControlOutput:
        """One control step; ``ref`` is a FlatReference (GPI, PID) or a PathReference (TFL)."""

    # Optional, for the per-tick path (the PID, GPI and TFL have them): ``step_wrench(t_us, est, ref)`` is
    # ``step`` returning ``(thrust_n, τx, τy, τz)`` as floats, and ``last_output()`` builds
    # that step's ControlOutput when the flight stack's ``output`` is read.


@dataclass(frozen=True, slots=True, kw_only=True)
class Setpoint:
    """What the flight stack is asked to fly at one control tick (from guidance/commander)."""

    controller: str  # "pid" | "gpi" | "tfl"
    ref: object  # FlatReference (pid, gpi) or mission.paths.PathReference (tfl)
    armed: bool = True  # False → rotors commanded to zero


# Setpoint(controller, ref, armed) positionally: the sources build one per control tick
setpoint_of = positional_builder(Setpoint)


class SetpointSource(Protocol):
    def setpoint(self, t_us: int, est: StateEstimate) -> Setpoint: ...
