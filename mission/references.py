"""Analytic trajectories: closed-form flat outputs with exact derivatives.

Each class implements ``mission.reference.Trajectory``. Positions are NED metres relative
to home (so an altitude of 2 m is z = −2).
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from mission.reference import FlatReference, Vec3


@dataclass(frozen=True, slots=True, kw_only=True)
class Hover:
    """Hold a point and a heading for ever."""

    pos_ned_m: Vec3
    yaw_rad: float = 0.0

    @property
    def duration_s(self) -> float:
        return math.inf

    def sample(self, t_s: float) -> FlatReference:
        return FlatReference(pos_ned_m=self.pos_ned_m, yaw_rad=self.yaw_rad)
