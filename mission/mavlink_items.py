"""Mission items as MAVLink carries them, validated: the one table of supported commands.

``MissionItem`` mirrors ``MISSION_ITEM_INT`` field for field, so a stored mission can be
served back exactly as it was uploaded. Conventions:

- ``param1..param4`` are ``float | None``; ``None`` is NaN on the wire ("unset").
- ``x``/``y`` are the integer wire values: for global frames latitude/longitude in
  degrees·1e7, for ``MAV_FRAME_LOCAL_NED`` north/east in metres·1e4, otherwise param5/6
  rounded to an integer. ``z`` is altitude in metres (up) for global frames, down in
  metres for ``LOCAL_NED``, else param7; ``None`` is NaN.
- ``item_from_wire(..., int_encoded=False)`` accepts the float encoding of the legacy
  ``MISSION_ITEM`` (x/y in degrees or metres) and converts it to the integer form.
  Non-INT frame numbers inside ``MISSION_ITEM_INT`` (MAVProxy sends frame 3) are kept as
  sent; only the encoding of x/y follows ``int_encoded``.

Bad items raise ``MissionItemError(result, reason)`` with the precise ``MAV_MISSION_RESULT``
(ArduPilot's ``mavlink_int_to_mission_cmd`` pattern). The enum values are the MAVLink
common dialect's (a test checks them against pymavlink), written out here so that the pure
core can import this module without pulling in pymavlink.

``COMMANDS`` is the single place that says which items are supported and what their
parameters mean; ``mission/README.md`` tabulates what each means for each controller.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Callable
from dataclasses import dataclass


class MissionResult(enum.IntEnum):
    """``MAV_MISSION_RESULT``."""

    ACCEPTED = 0
    ERROR = 1
    UNSUPPORTED_FRAME = 2
    UNSUPPORTED = 3
    NO_SPACE = 4
    INVALID = 5
    INVALID_PARAM1 = 6
    INVALID_PARAM2 = 7
    INVALID_PARAM3 = 8
    INVALID_PARAM4 = 9
    INVALID_PARAM5_X = 10
    INVALID_PARAM6_Y = 11
    INVALID_PARAM7 = 12
    INVALID_SEQUENCE = 13
    DENIED = 14
    OPERATION_CANCELLED = 15


class Frame(enum.IntEnum):
    """The ``MAV_FRAME`` values a mission item may use here."""

    GLOBAL = 0  # lat, lon, alt AMSL
    LOCAL_NED = 1  # north, east, down metres from home
    MISSION = 2  # no position
    GLOBAL_RELATIVE_ALT = 3  # lat, lon, alt above home
    GLOBAL_INT = 5
    GLOBAL_RELATIVE_ALT_INT = 6


GLOBAL_FRAMES = frozenset({Frame.GLOBAL, Frame.GLOBAL_INT, Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL_RELATIVE_ALT_INT})
RELATIVE_ALT_FRAMES = frozenset({Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL_RELATIVE_ALT_INT})
POSITION_FRAMES = GLOBAL_FRAMES | {Frame.LOCAL_NED}
ANY_FRAME = POSITION_FRAMES | {Frame.MISSION}

MAV_MISSION_TYPE_MISSION = 0


class Cmd(enum.IntEnum):
    """``MAV_CMD`` values of the supported items (and the user commands we define)."""

    NAV_WAYPOINT = 16
    NAV_LOITER_TIME = 19
    NAV_RETURN_TO_LAUNCH = 20
    NAV_LAND = 21
    NAV_TAKEOFF = 22
    NAV_SPLINE_WAYPOINT = 82
    NAV_DELAY = 93
    CONDITION_YAW = 115
    DO_CHANGE_SPEED = 178
    # The user range, MAV_CMD_USER_1..5 (31010..31014), for what standard items cannot say.
    USER_1_PATH_CIRCLE = 31010
    USER_2_SPEED_PROFILE = 31011
    USER_3_YAW_PROFILE = 31012
    USER_4_CONTROLLER = 31013


class YawProfileKind(enum.IntEnum):
    """``USER_3_YAW_PROFILE`` param1: yaw along a path as a function of arc length λ."""

    TANGENT = 0  # ψ = heading of the path tangent + p2
    CONSTANT = 1  # ψ = p2
    SINE = 2  # ψ = p2 + p3·sin(p4·λ)      (p3 in deg, p4 in rad/m)


# The controller choices, by number: USER_4_CONTROLLER param1, and the vehicle's QS_CTRL and
# QS_CTRL_GND. "paper" is the paper controllers: GPI flies trajectories, TFL paths
# (quadsitl.control.registry.controller_for says which controller each choice flies with).
CONTROLLERS = ("pid", "gpi", "tfl", "paper")


class MissionItemError(ValueError):
    """A mission item cannot be accepted; ``result`` is the ``MAV_MISSION_RESULT`` to send."""

    def __init__(self, result: MissionResult | int, reason: str, seq: int | None = None) -> None:
        self.result = MissionResult(result)
        self.reason = reason
        self.seq = seq
        where = f"item {seq}: " if seq is not None else ""
        super().__init__(f"{where}{reason} ({self.result.name})")


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionItem:
    """One ``MISSION_ITEM_INT`` (see the module docstring for units and encodings)."""

    seq: int
    frame: int
    command: int
    current: int = 0
    autocontinue: int = 1
    param1: float | None = None
    param2: float | None = None
    param3: float | None = None
    param4: float | None = None
    x: int = 0
    y: int = 0
    z: float | None = None
    mission_type: int = MAV_MISSION_TYPE_MISSION

    @property
    def params(self) -> tuple[float | None, float | None, float | None, float | None]:
        return (self.param1, self.param2, self.param3, self.param4)

    @property
    def is_global(self) -> bool:
        return self.frame in GLOBAL_FRAMES

    @property
    def lat_deg(self) -> float:
        return self.x / 1e7

    @property
    def lon_deg(self) -> float:
        return self.y / 1e7

    @property
    def local_ned_m(self) -> tuple[float, float, float]:
        """North, east, down (LOCAL_NED frame only)."""
        return (self.x / 1e4, self.y / 1e4, self.z if self.z is not None else 0.0)

    @property
    def has_position(self) -> bool:
        """True when x/y give a horizontal position (0, 0 in a global frame means "here")."""
        if self.frame == Frame.LOCAL_NED:
            return True
        return self.frame in GLOBAL_FRAMES and not (self.x == 0 and self.y == 0)

    @property
    def name(self) -> str:
        spec = COMMANDS.get(self.command)
        return spec.name if spec else f"MAV_CMD {self.command}"


# --- the table of supported commands ---------------------------------------------------

ParamCheck = Callable[[float | None], str | None]  # returns a reason when bad


def _any(v: float | None) -> str | None:
    return None


def _unused(v: float | None) -> str | None:
    return None  # clients send 0 or NaN in unused params; both are accepted


def _ge0(v: float | None) -> str | None:
    return None if v is None or v >= 0.0 else f"must be ≥ 0, got {v:g}"


def _gt0_required(v: float | None) -> str | None:
    if v is None:
        return "is required"
    return None if v > 0.0 else f"must be > 0, got {v:g}"


def _gt0(v: float | None) -> str | None:
    return None if v is None or v > 0.0 else f"must be > 0, got {v:g}"


def _ge0_required(v: float | None) -> str | None:
    if v is None:
        return "is required"
    return None if v >= 0.0 else f"must be ≥ 0, got {v:g}"


def _one_of(*allowed: float, required: bool = False) -> ParamCheck:
    def check(v: float | None) -> str | None:
        if v is None:
            return "is required" if required else None
        if v in allowed:
            return None
        return f"must be one of {', '.join(f'{a:g}' for a in allowed)}, got {v:g}"

    return check


def _yaw_deg(v: float | None) -> str | None:
    return None  # any finite angle (degrees), wrapped; None = face the direction of travel


def _required(v: float | None) -> str | None:
    return "is required" if v is None else None


def _speed(v: float | None) -> str | None:
    if v is None or v in (-1.0, -2.0):  # −1/−2: no change (MAVLink)
        return None
    return None if 0.0 < v <= 50.0 else f"must be in (0, 50] m/s or −1 (no change), got {v:g}"


def _signed_speed(v: float | None) -> str | None:
    if v is None:
        return "is required"
    return None if abs(v) <= 50.0 else f"must be within ±50 m/s, got {v:g}"


def _delay_tod(v: float | None) -> str | None:
    # NAV_DELAY time-of-day form (hour/min/sec) is not supported: only −1 / unset
    return None if v is None or v == -1.0 else "time-of-day delays are not supported (use param1 seconds)"


@dataclass(frozen=True, slots=True)
class CommandSpec:
    name: str
    frames: frozenset[int]
    needs_position: bool  # x/y required (global (0, 0) allowed only when False)
    needs_altitude: bool  # z required (finite)
    checks: tuple[ParamCheck, ParamCheck, ParamCheck, ParamCheck]
    params_doc: tuple[str, str, str, str]


COMMANDS: dict[int, CommandSpec] = {
    Cmd.NAV_WAYPOINT: CommandSpec(
        "NAV_WAYPOINT", POSITION_FRAMES, True, True, (_ge0, _ge0, _any, _yaw_deg),
        ("hold s", "acceptance radius m", "pass radius (ignored)", "yaw deg (NaN: face travel)"),
    ),
    Cmd.NAV_LOITER_TIME: CommandSpec(
        "NAV_LOITER_TIME", POSITION_FRAMES, True, True, (_ge0_required, _unused, _any, _unused),
        ("hold s", "heading required (ignored)", "radius (ignored, multicopter)", "xtrack (ignored)"),
    ),
    Cmd.NAV_RETURN_TO_LAUNCH: CommandSpec(
        "NAV_RETURN_TO_LAUNCH", ANY_FRAME, False, False, (_unused,) * 4, ("",) * 4,
    ),
    Cmd.NAV_LAND: CommandSpec(
        "NAV_LAND", POSITION_FRAMES | {Frame.MISSION}, False, False,
        (_unused, _unused, _unused, _yaw_deg),
        ("abort alt (ignored)", "land mode (ignored)", "", "yaw deg (NaN: keep)"),
    ),
    Cmd.NAV_TAKEOFF: CommandSpec(
        "NAV_TAKEOFF", POSITION_FRAMES, False, True, (_unused, _unused, _unused, _yaw_deg),
        ("pitch (ignored)", "", "", "yaw deg (NaN: keep)"),
    ),
    Cmd.NAV_SPLINE_WAYPOINT: CommandSpec(
        "NAV_SPLINE_WAYPOINT", POSITION_FRAMES, True, True, (_ge0, _unused, _unused, _unused),
        ("hold s", "", "", ""),
    ),
    Cmd.NAV_DELAY: CommandSpec(
        "NAV_DELAY", ANY_FRAME, False, False, (_ge0_required, _delay_tod, _delay_tod, _delay_tod),
        ("delay s", "hour (−1)", "minute (−1)", "second (−1)"),
    ),
    Cmd.CONDITION_YAW: CommandSpec(
        "CONDITION_YAW", ANY_FRAME, False, False,
        (_required, _ge0, _one_of(-1.0, 0.0, 1.0), _one_of(0.0, 1.0)),
        ("angle deg", "rate deg/s (0/NaN: default)", "direction −1 ccw, 1 cw, 0 shortest", "0 absolute, 1 relative"),
    ),
    Cmd.DO_CHANGE_SPEED: CommandSpec(
        "DO_CHANGE_SPEED", ANY_FRAME, False, False,
        (_one_of(0.0, 1.0, 2.0, 3.0), _speed, _unused, _unused),
        ("speed type 0 air, 1 ground, 2 climb, 3 descent", "speed m/s (−1: no change)", "throttle (ignored)", "(ignored)"),
    ),
    Cmd.USER_1_PATH_CIRCLE: CommandSpec(
        "USER_1_PATH_CIRCLE", POSITION_FRAMES, True, True,
        (_gt0_required, _one_of(-1.0, 1.0), _gt0, _any),
        ("radius m", "direction 1 clockwise seen from above (default), −1 counter-clockwise", "turns (default 1)", "start bearing deg from the centre (default 0 = north)"),
    ),
    Cmd.USER_2_SPEED_PROFILE: CommandSpec(
        "USER_2_SPEED_PROFILE", ANY_FRAME, False, False, (_signed_speed, _gt0, _unused, _unused),
        ("speed m/s along the path (negative: reverse)", "duration s (NaN: until the path ends)", "", ""),
    ),
    Cmd.USER_3_YAW_PROFILE: CommandSpec(
        "USER_3_YAW_PROFILE", ANY_FRAME, False, False,
        (_one_of(*(float(k) for k in YawProfileKind), required=True), _any, _any, _any),
        ("kind 0 tangent, 1 constant, 2 sine", "ψ0 deg (offset for tangent and sine)", "amplitude deg (sine)", "wavenumber rad/m (sine)"),
    ),
    Cmd.USER_4_CONTROLLER: CommandSpec(
        "USER_4_CONTROLLER", ANY_FRAME, False, False,
        (_one_of(*(float(i) for i in range(len(CONTROLLERS))), required=True), _unused, _unused, _unused),
        ("controller 0 pid, 1 gpi, 2 tfl, 3 paper (gpi trajectories, tfl paths)", "", "", ""),
    ),
}

_PARAM_RESULTS = (
    MissionResult.INVALID_PARAM1,
    MissionResult.INVALID_PARAM2,
    MissionResult.INVALID_PARAM3,
    MissionResult.INVALID_PARAM4,
)
_MAX_ABS_ALT_M = 20_000.0


def _param(value: float, index: int, seq: int) -> float | None:
    v = float(value)
    if math.isnan(v):
        return None
    if not math.isfinite(v):
        raise MissionItemError(_PARAM_RESULTS[index], f"param{index + 1} must be finite, got {v}", seq)
    return v


def _to_int_coord(value: float, scale: float, result: MissionResult, what: str, seq: int) -> int:
    v = float(value)
    if not math.isfinite(v):
        raise MissionItemError(result, f"{what} must be finite, got {v}", seq)
    if abs(v * scale) >= 2**31:
        raise MissionItemError(result, f"{what} out of range: {v:g}", seq)
    return round(v * scale)


def item_from_wire(
    *,
    seq: int,
    frame: int,
    command: int,
    current: int = 0,
    autocontinue: int = 1,
    param1: float,
    param2: float,
    param3: float,
    param4: float,
    x: int | float,
    y: int | float,
    z: float,
    mission_type: int = MAV_MISSION_TYPE_MISSION,
    int_encoded: bool,
    target_system: int | None = None,
    target_component: int | None = None,
    mavpackettype: str | None = None,
) -> MissionItem:
    """Validate the fields of a ``MISSION_ITEM_INT`` (or float ``MISSION_ITEM``).

    Raises ``MissionItemError`` with the precise ``MAV_MISSION_RESULT``.
    """
    if mission_type != MAV_MISSION_TYPE_MISSION:
        raise MissionItemError(MissionResult.UNSUPPORTED, f"mission_type {mission_type} (only MISSION is supported)", seq)
    if seq < 0:
        raise MissionItemError(MissionResult.INVALID_SEQUENCE, f"negative seq {seq}", seq)
    spec = COMMANDS.get(command)
    if spec is None:
        raise MissionItemError(MissionResult.UNSUPPORTED, f"unsupported command {command}", seq)
    if frame not in spec.frames:
        raise MissionItemError(
            MissionResult.UNSUPPORTED_FRAME, f"{spec.name}: frame {frame} not supported", seq
        )
    params = [_param(v, i, seq) for i, v in enumerate((param1, param2, param3, param4))]
    for i, (check, v) in enumerate(zip(spec.checks, params)):
        reason = check(v)
        if reason:
            raise MissionItemError(_PARAM_RESULTS[i], f"{spec.name}: param{i + 1} ({spec.params_doc[i] or 'unused'}) {reason}", seq)
    xi, yi = _coords(spec, frame, x, y, int_encoded, seq)
    zf = _altitude(spec, frame, z, seq)
    return MissionItem(
        seq=int(seq), frame=int(frame), command=int(command), current=1 if current else 0,
        autocontinue=1 if autocontinue else 0,
        param1=params[0], param2=params[1], param3=params[2], param4=params[3],
        x=xi, y=yi, z=zf, mission_type=mission_type,
    )


def _coords(spec: CommandSpec, frame: int, x: float, y: float, int_encoded: bool, seq: int) -> tuple[int, int]:
    if frame in GLOBAL_FRAMES:
        if int_encoded:
            xi, yi = int(x), int(y)
        else:
            xi = _to_int_coord(x, 1e7, MissionResult.INVALID_PARAM5_X, "latitude", seq)
            yi = _to_int_coord(y, 1e7, MissionResult.INVALID_PARAM6_Y, "longitude", seq)
        if not -900_000_000 <= xi <= 900_000_000:
            raise MissionItemError(MissionResult.INVALID_PARAM5_X, f"latitude {xi * 1e-7:g}° out of range", seq)
        if not -1_800_000_000 <= yi <= 1_800_000_000:
            raise MissionItemError(MissionResult.INVALID_PARAM6_Y, f"longitude {yi * 1e-7:g}° out of range", seq)
        if spec.needs_position and xi == 0 and yi == 0:
            raise MissionItemError(MissionResult.INVALID_PARAM5_X, f"{spec.name}: latitude/longitude (0, 0) is not a position", seq)
        return xi, yi
    if frame == Frame.LOCAL_NED:
        if int_encoded:
            return int(x), int(y)
        return (
            _to_int_coord(x, 1e4, MissionResult.INVALID_PARAM5_X, "x (north m)", seq),
            _to_int_coord(y, 1e4, MissionResult.INVALID_PARAM6_Y, "y (east m)", seq),
        )
    # frame MISSION: x/y are unused params; NaN (float encoding) means unset
    def raw(v: float) -> int:
        f = float(v)
        return round(f) if math.isfinite(f) and abs(f) < 2**31 else 0

    return (int(x), int(y)) if int_encoded else (raw(x), raw(y))


def _altitude(spec: CommandSpec, frame: int, z: float, seq: int) -> float | None:
    zf = float(z)
    if math.isnan(zf):
        if spec.needs_altitude:
            raise MissionItemError(MissionResult.INVALID_PARAM7, f"{spec.name}: altitude is required", seq)
        return None
    if not math.isfinite(zf):
        raise MissionItemError(MissionResult.INVALID_PARAM7, f"{spec.name}: altitude must be finite", seq)
    if frame in POSITION_FRAMES and abs(zf) > _MAX_ABS_ALT_M:
        raise MissionItemError(MissionResult.INVALID_PARAM7, f"{spec.name}: altitude {zf:g} m out of range", seq)
    return zf


def _nan(v: float | None) -> float:
    return math.nan if v is None else v


def item_to_wire(item: MissionItem) -> dict[str, int | float]:
    """Fields for ``MISSION_ITEM_INT`` (without target ids); ``None`` becomes NaN."""
    return {
        "seq": item.seq,
        "frame": item.frame,
        "command": item.command,
        "current": item.current,
        "autocontinue": item.autocontinue,
        "param1": _nan(item.param1),
        "param2": _nan(item.param2),
        "param3": _nan(item.param3),
        "param4": _nan(item.param4),
        "x": item.x,
        "y": item.y,
        "z": _nan(item.z),
        "mission_type": item.mission_type,
    }


def validate_items(items: list[MissionItem] | tuple[MissionItem, ...]) -> None:
    """Whole-mission checks: seq numbers 0..n−1 in order."""
    for i, item in enumerate(items):
        if item.seq != i:
            raise MissionItemError(MissionResult.INVALID_SEQUENCE, f"expected seq {i}, got {item.seq}", item.seq)
