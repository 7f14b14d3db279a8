"""What a controller is asked to fly: flat-output references (trajectories) and paths.

A *trajectory* is time-parameterised: at each time it gives the flat outputs of the
quadrotor — position (NED, metres, relative to home) with derivatives up to snap, and yaw
with derivatives up to its second — which is everything GPI (and the baseline) needs.

A *path* is geometric (see ``mission.paths``): a regular curve with a projection, plus a
motion command along it; TFL flies those.

Vectors are tuples of floats (see ``firmware_sim.bus`` for why).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

from qsconfig.positional import positional_builder

Vec3 = tuple[float, float, float]
ZERO3: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class FlatReference:
    """Flat outputs (x, y, z, ψ) in NED and their derivatives at one instant."""

    pos_ned_m: Vec3
    vel_ned_m_s: Vec3 = ZERO3
    acc_ned_m_s2: Vec3 = ZERO3
    jerk_ned_m_s3: Vec3 = ZERO3
    snap_ned_m_s4: Vec3 = ZERO3
    yaw_rad: float = 0.0
    yaw_rate_rad_s: float = 0.0
    yaw_acc_rad_s2: float = 0.0


# FlatReference(pos, vel, acc, jerk, snap, ψ, ψ̇, ψ̈) positionally, for the samplers that run
# every control tick (the same object as the keyword form, at half its cost)
flat_reference = positional_builder(FlatReference)

class Trajectory(Protocol):
    """A time-parameterised reference; ``t_s`` is seconds since the trajectory started."""

    @property
    def duration_s(self) -> float:  # math.inf for references that never end
        ...

    def sample(self, t_s: float) -> FlatReference: ...
