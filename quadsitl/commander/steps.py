"""The commander's move queue: what each queued step means (turned into motion when it starts)."""

from __future__ import annotations

from dataclasses import dataclass

from mission.reference import Vec3

@dataclass(frozen=True, slots=True)
class Goto:
    pos_ned_m: Vec3
    yaw_rad: float | None = None  # None: keep the heading
    speed_m_s: float | None = None  # None: cruise speed (or the climb speed for take-off)
    accept_m: float = 1.0
    takeoff: bool = False


@dataclass(frozen=True, slots=True)
class Wait:
    seconds: float


@dataclass(frozen=True, slots=True)
class Land:
    pass


@dataclass(frozen=True, slots=True)
class Reached:
    seq: int


@dataclass(frozen=True, slots=True)
class MissionDone:
    pass


@dataclass(frozen=True, slots=True)
class StartPlan:
    """Fly the mission from ``mission_seq`` with ``quadsitl.guidance.mission.plan_mission``."""


Step = Goto | Wait | Land | Reached | MissionDone | StartPlan
