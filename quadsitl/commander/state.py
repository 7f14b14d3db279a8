"""Flight modes, their transitions (one table), results and the events the commander emits.

Pure types: the PX4 ``custom_mode`` encoding of each mode lives in ``quadsitl.link.convert``.

``TRANSITIONS[mode]`` lists the conditions a mode needs to be entered; ``check_transition``
applies them and gives the reason for a refusal (sent as COMMAND_ACK DENIED + STATUSTEXT).
"""

from __future__ import annotations

import enum
from dataclasses import dataclass


class Mode(enum.Enum):
    HOLD = "hold"  # PX4 AUTO.LOITER
    POSITION = "position"  # PX4 POSCTL (no RC here: behaves as Hold)
    MISSION = "mission"  # PX4 AUTO.MISSION
    TAKEOFF = "takeoff"  # PX4 AUTO.TAKEOFF
    LAND = "land"  # PX4 AUTO.LAND
    RTL = "rtl"  # PX4 AUTO.RTL
    OFFBOARD = "offboard"  # PX4 OFFBOARD


class Need(enum.Enum):
    MISSION = "a mission is uploaded"
    OFFBOARD_STREAM = "offboard setpoints are streaming"
    POSITION = "a position estimate is valid"
    AIRBORNE = "the vehicle is airborne"
    HOME = "home is set"


# mode → what must hold to enter it (from any mode; every mode may be left for any other)
TRANSITIONS: dict[Mode, frozenset[Need]] = {
    Mode.HOLD: frozenset(),
    Mode.POSITION: frozenset({Need.POSITION}),
    Mode.MISSION: frozenset({Need.MISSION, Need.POSITION}),
    Mode.TAKEOFF: frozenset({Need.POSITION}),
    Mode.LAND: frozenset(),
    Mode.RTL: frozenset({Need.POSITION, Need.HOME}),
    Mode.OFFBOARD: frozenset({Need.OFFBOARD_STREAM, Need.POSITION}),
}

# modes in which arming is allowed (arming in Land or RTL makes no sense)
ARMABLE_MODES = frozenset({Mode.HOLD, Mode.POSITION, Mode.MISSION, Mode.TAKEOFF, Mode.OFFBOARD})


def check_transition(target: Mode, satisfied: frozenset[Need]) -> str | None:
    """None if ``target`` may be entered now, else the reason it may not."""
    missing = [n for n in TRANSITIONS[target] if n not in satisfied]
    if not missing:
        return None
    return f"{target.value}: needs " + " and ".join(sorted(n.value for n in missing))


class Result(enum.Enum):
    """Outcome of a request (MAV_RESULT on the wire)."""

    ACCEPTED = "accepted"
    TEMPORARILY_REJECTED = "temporarily_rejected"
    DENIED = "denied"
    UNSUPPORTED = "unsupported"
    FAILED = "failed"


@dataclass(frozen=True, slots=True)
class Reply:
    result: Result
    reason: str = ""

    @property
    def ok(self) -> bool:
        return self.result is Result.ACCEPTED


OK = Reply(Result.ACCEPTED)


class Severity(enum.IntEnum):
    """MAV_SEVERITY values (plain ints: no pymavlink in the core)."""

    EMERGENCY = 0
    ALERT = 1
    CRITICAL = 2
    ERROR = 3
    WARNING = 4
    NOTICE = 5
    INFO = 6
    DEBUG = 7


class MissionState(enum.IntEnum):
    """MISSION_STATE values for MISSION_CURRENT.mission_state."""

    UNKNOWN = 0
    NO_MISSION = 1
    NOT_STARTED = 2
    ACTIVE = 3
    PAUSED = 4
    COMPLETE = 5


class LandedState(enum.IntEnum):
    """MAV_LANDED_STATE values."""

    UNDEFINED = 0
    ON_GROUND = 1
    IN_AIR = 2
    TAKEOFF = 3
    LANDING = 4


@dataclass(frozen=True, slots=True)
class StatusText:
    severity: Severity
    text: str


@dataclass(frozen=True, slots=True)
class ItemReached:
    seq: int


Event = StatusText | ItemReached
