"""Our YAML mission format: mission items in readable units, round-tripping every field.

```yaml
home: {lat_deg: 47.3977418, lon_deg: 8.5455939, alt_amsl_m: 488.0}   # optional
items:
  - takeoff: {alt_m: 5}
  - waypoint: {ned_m: [10, 0], alt_m: 5, hold_s: 1, yaw_deg: 90}      # metres from home
  - waypoint: {lat_deg: 47.39785, lon_deg: 8.54561, alt_m: 5}          # or latitude/longitude
  - speed: {kind: ground, m_s: 3}
  - land: {}
```

Positions: ``ned_m: [north, east]`` (``MAV_FRAME_LOCAL_NED``; ``alt_m`` up from home) or
``lat_deg``/``lon_deg`` with ``alt_m`` (above home, ``GLOBAL_RELATIVE_ALT_INT``) or
``alt_amsl_m`` (``GLOBAL_INT``). Angles in degrees, times in seconds, speeds in m/s, as
MAVLink carries them. Each item is a one-key mapping; ``ITEM_KEYS`` says which key is which
command and which parameter. A key that is absent is unset (NaN on the wire); ``frame:`` and
``autocontinue:`` appear only when they differ from the defaults, and unnamed parameters
as ``param3:`` etc., so that items → YAML → items is exact (lat/lon to 1e-7°, ``current``
excepted: it is set on seq 0 as clients send it).

Errors name the file, the line and the key path (``items[3].waypoint.hold_s``) and say why.
"""

from __future__ import annotations

import math
from collections.abc import Mapping
from pathlib import Path
from typing import Any

import yaml

from mission.formats.common import MissionFile, MissionFormatError, checked_item, renumber
from mission.geo import GeoPoint
from mission.mavlink_items import CONTROLLERS, Cmd, Frame, MissionItem, YawProfileKind

# key → (command, names of param1..4 (None: unnamed, written as paramN), positional?)
ITEM_KEYS: dict[str, tuple[int, tuple[str | None, str | None, str | None, str | None], bool]] = {
    "takeoff": (Cmd.NAV_TAKEOFF, ("pitch_deg", None, None, "yaw_deg"), True),
    "waypoint": (Cmd.NAV_WAYPOINT, ("hold_s", "acceptance_m", "pass_radius_m", "yaw_deg"), True),
    "spline": (Cmd.NAV_SPLINE_WAYPOINT, ("hold_s", None, None, None), True),
    "loiter": (Cmd.NAV_LOITER_TIME, ("time_s", "heading_required", "radius_m", "xtrack"), True),
    "land": (Cmd.NAV_LAND, ("abort_alt_m", "land_mode", None, "yaw_deg"), True),
    "rtl": (Cmd.NAV_RETURN_TO_LAUNCH, (None, None, None, None), False),
    "delay": (Cmd.NAV_DELAY, ("time_s", "hour", "minute", "second"), False),
    "yaw": (Cmd.CONDITION_YAW, ("deg", "rate_deg_s", "direction", "relative"), False),
    "speed": (Cmd.DO_CHANGE_SPEED, ("kind", "m_s", "throttle", None), False),
    "circle": (Cmd.USER_1_PATH_CIRCLE, ("radius_m", "direction", "turns", "start_bearing_deg"), True),
    "speed_profile": (Cmd.USER_2_SPEED_PROFILE, ("m_s", "duration_s", None, None), False),
    "yaw_profile": (Cmd.USER_3_YAW_PROFILE, ("kind", "offset_deg", "amplitude_deg", "wavenumber_rad_m"), False),
    "controller": (Cmd.USER_4_CONTROLLER, ("name", None, None, None), False),
}
_KEY_OF = {cmd: key for key, (cmd, _, _) in ITEM_KEYS.items()}

# parameters with symbolic values: (item key, param name) → {name: number}
SYMBOLS: dict[tuple[str, str], dict[str | bool, float]] = {
    ("speed", "kind"): {"air": 0.0, "ground": 1.0, "climb": 2.0, "descent": 3.0},
    ("yaw", "direction"): {"ccw": -1.0, "shortest": 0.0, "cw": 1.0},
    ("yaw", "relative"): {False: 0.0, True: 1.0},
    ("circle", "direction"): {"cw": 1.0, "ccw": -1.0},
    ("yaw_profile", "kind"): {k.name.lower(): float(k.value) for k in YawProfileKind},
    ("controller", "name"): {name: float(i) for i, name in enumerate(CONTROLLERS)},
}
_POSITION_KEYS = ("ned_m", "lat_deg", "lon_deg", "alt_m", "alt_amsl_m")
_RAW_KEYS = ("frame", "autocontinue", "x", "y", "z")


# ------------------------------------------------------------------ reading
def _line(node: yaml.Node | None, parts: list[str | int]) -> int | None:
    """1-based line of the node at ``parts`` (as deep as it exists) in a composed tree."""
    line = node.start_mark.line + 1 if node is not None else None
    for p in parts:
        if isinstance(node, yaml.MappingNode):
            nxt = next((v for k, v in node.value if k.value == p), None)
        elif isinstance(node, yaml.SequenceNode) and isinstance(p, int) and p < len(node.value):
            nxt = node.value[p]
        else:
            nxt = None
        if nxt is None:
            break
        node = nxt
        line = node.start_mark.line + 1
    return line


def _path(parts: list[str | int]) -> str:
    out = ""
    for p in parts:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out


class _Reader:
    def __init__(self, text: str, source: str | None) -> None:
        self.source = source
        try:
            self.node = yaml.compose(text)
            self.data = yaml.safe_load(text)
        except yaml.YAMLError as exc:
            mark = getattr(exc, "problem_mark", None)
            raise MissionFormatError(f"YAML syntax error: {getattr(exc, 'problem', None) or exc}", source=source,
                                     line=mark.line + 1 if mark else None) from None

    def error(self, parts: list[str | int], reason: str) -> MissionFormatError:
        return MissionFormatError(reason, source=self.source, line=_line(self.node, parts), key_path=_path(parts))

    def number(self, value: Any, parts: list[str | int]) -> float:
        if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
            raise self.error(parts, f"must be a finite number, got {value!r}")
        return float(value)

    def mission(self) -> MissionFile:
        data = self.data
        if not isinstance(data, Mapping):
            raise self.error([], "a mission file must be a mapping with an 'items' list")
        unknown = sorted(set(data) - {"home", "items"})
        if unknown:
            raise self.error([unknown[0]], "unknown key (allowed: home, items)")
        home = self.home(data.get("home")) if data.get("home") is not None else None
        items = data.get("items")
        if not isinstance(items, list):
            raise self.error(["items"], "is required and must be a list")
        out = [self.item(entry, i) for i, entry in enumerate(items)]
        return MissionFile(items=renumber(out), home=home)

    def home(self, h: Any) -> GeoPoint:
        if not isinstance(h, Mapping) or set(h) - {"lat_deg", "lon_deg", "alt_amsl_m"} or not {"lat_deg", "lon_deg"} <= set(h):
            raise self.error(["home"], "must be {lat_deg, lon_deg, alt_amsl_m}")
        vals = {k: self.number(v, ["home", k]) for k, v in h.items()}
        try:
            return GeoPoint(**vals)
        except ValueError as exc:
            raise self.error(["home"], str(exc)) from None

    def item(self, entry: Any, i: int) -> MissionItem:
        where: list[str | int] = ["items", i]
        if not isinstance(entry, Mapping) or len(entry) != 1:
            raise self.error(where, f"each item is a one-key mapping, one of: {', '.join(ITEM_KEYS)}")
        (key, body), = entry.items()
        if key not in ITEM_KEYS:
            raise self.error(where + [str(key)], f"unknown item (allowed: {', '.join(ITEM_KEYS)})")
        body = {} if body is None else body
        where.append(key)
        if not isinstance(body, Mapping):
            raise self.error(where, "must be a mapping of parameters")
        cmd, names, positional = ITEM_KEYS[key]
        slot = {n if n else f"param{k + 1}": k for k, n in enumerate(names)}
        allowed = list(slot) + (list(_POSITION_KEYS) if positional else []) + list(_RAW_KEYS)
        for k in body:
            if k not in allowed:
                raise self.error(where + [str(k)], f"unknown key (allowed: {', '.join(allowed)})")
        params: list[float] = [math.nan] * 4
        for name, k in slot.items():
            if name in body:
                params[k] = self.param(key, name, body[name], where + [name])
        frame, x, y, z = self.position(body, where, positional)
        fields = dict(seq=i, frame=frame, command=cmd, current=0,
                      autocontinue=1 if self.flag(body, "autocontinue", where) else 0,
                      param1=params[0], param2=params[1], param3=params[2], param4=params[3],
                      x=x, y=y, z=z, mission_type=0)
        return checked_item(fields, int_encoded=True, source=self.source, line=_line(self.node, where),
                            key_path=_path(where))

    def param(self, key: str, name: str, value: Any, parts: list[str | int]) -> float:
        table = SYMBOLS.get((key, name))
        if (table is not None and not isinstance(value, (int, float))) or isinstance(value, bool):
            if table is None or value not in table:
                choices = ", ".join(str(c).lower() for c in table) if table else "a number"
                raise self.error(parts, f"must be one of {choices}, got {value!r}")
            return table[value]
        return self.number(value, parts)

    def flag(self, body: Mapping, name: str, where: list[str | int]) -> bool:
        v = body.get(name, True)
        if not isinstance(v, bool):
            raise self.error(where + [name], f"must be true or false, got {v!r}")
        return v

    def position(self, body: Mapping, where: list[str | int], positional: bool) -> tuple[int, int, int, float]:
        has_ned, has_ll = "ned_m" in body, "lat_deg" in body or "lon_deg" in body
        if has_ned and has_ll:
            raise self.error(where + ["ned_m"], "give either ned_m or lat_deg/lon_deg, not both")
        if "alt_m" in body and "alt_amsl_m" in body:
            raise self.error(where + ["alt_amsl_m"], "give either alt_m or alt_amsl_m, not both")
        if has_ll and not ("lat_deg" in body and "lon_deg" in body):
            raise self.error(where + ["lat_deg" if "lat_deg" not in body else "lon_deg"], "is required with the other")
        default_frame = _default_frame(body)
        alt = None
        for k in ("alt_m", "alt_amsl_m"):
            if k in body:
                alt = self.number(body[k], where + [k])
        x = y = 0
        if has_ned:
            ne = body["ned_m"]
            if not isinstance(ne, list) or len(ne) != 2:
                raise self.error(where + ["ned_m"], "must be [north_m, east_m]")
            n, e = (self.number(v, where + ["ned_m", j]) for j, v in enumerate(ne))
            x, y = round(n * 1e4), round(e * 1e4)
            z = -alt if alt is not None else math.nan
        elif has_ll:
            lat, lon = self.number(body["lat_deg"], where + ["lat_deg"]), self.number(body["lon_deg"], where + ["lon_deg"])
            if abs(lat) > 90.0:
                raise self.error(where + ["lat_deg"], f"must be in [-90, 90], got {lat:g}")
            if abs(lon) > 180.0:
                raise self.error(where + ["lon_deg"], f"must be in [-180, 180], got {lon:g}")
            x, y = round(lat * 1e7), round(lon * 1e7)
            z = alt if alt is not None else math.nan
        else:
            z = alt if alt is not None else math.nan
        frame = body.get("frame", int(default_frame))
        if isinstance(frame, bool) or not isinstance(frame, int):
            raise self.error(where + ["frame"], f"must be a MAV_FRAME number, got {frame!r}")
        for k in ("x", "y"):
            if k in body:
                v = body[k]
                if isinstance(v, bool) or not isinstance(v, int):
                    raise self.error(where + [k], f"must be an integer, got {v!r}")
                x, y = (v, y) if k == "x" else (x, v)
        if "z" in body:
            z = self.number(body["z"], where + ["z"])
        return frame, x, y, z


def _default_frame(body: Mapping) -> Frame:
    """The frame an item's position keys imply (``frame:`` overrides it)."""
    if "ned_m" in body:
        return Frame.LOCAL_NED
    if "alt_amsl_m" in body:
        return Frame.GLOBAL_INT
    if "lat_deg" in body or "lon_deg" in body or "alt_m" in body:
        return Frame.GLOBAL_RELATIVE_ALT_INT
    return Frame.MISSION


def loads(text: str, source: str | None = None) -> MissionFile:
    return _Reader(text, source).mission()


# ------------------------------------------------------------------ writing
def _num(v: float) -> float | int:
    return int(v) if float(v).is_integer() and abs(v) < 1e15 else v


def item_to_mapping(item: MissionItem) -> dict[str, Any]:
    key = _KEY_OF.get(item.command)
    if key is None:
        raise MissionFormatError(f"item {item.seq}: command {item.command} has no YAML form")
    _, names, _ = ITEM_KEYS[key]
    body: dict[str, Any] = {}
    frame = item.frame
    if frame == Frame.LOCAL_NED:
        body["ned_m"] = [_num(item.x / 1e4), _num(item.y / 1e4)]
        if item.z is not None:
            body["alt_m"] = _num(-item.z)
    elif frame in (Frame.GLOBAL, Frame.GLOBAL_INT, Frame.GLOBAL_RELATIVE_ALT, Frame.GLOBAL_RELATIVE_ALT_INT):
        if item.x or item.y:
            body["lat_deg"] = item.x / 1e7
            body["lon_deg"] = item.y / 1e7
        if item.z is not None:
            body["alt_amsl_m" if frame in (Frame.GLOBAL, Frame.GLOBAL_INT) else "alt_m"] = _num(item.z)
    else:
        if item.x:
            body["x"] = item.x
        if item.y:
            body["y"] = item.y
        if item.z is not None:
            body["z"] = _num(item.z)
    if frame != _default_frame(body):
        body["frame"] = int(frame)
    for k, (name, v) in enumerate(zip(names, item.params)):
        if v is None:
            continue
        name = name or f"param{k + 1}"
        table = SYMBOLS.get((key, name))
        sym = next((s for s, val in table.items() if val == v), None) if table else None
        body[name] = sym if sym is not None else _num(v)
    if not item.autocontinue:
        body["autocontinue"] = False
    return {key: body}


class _FlowDumper(yaml.SafeDumper):
    pass


def _represent_list(dumper: yaml.SafeDumper, data: list) -> yaml.Node:
    return dumper.represent_sequence("tag:yaml.org,2002:seq", data, flow_style=True)


_FlowDumper.add_representer(list, _represent_list)


def dumps(mission: MissionFile) -> str:
    lines = ["# quadsitl mission (mission/formats/yaml_format.py): metres, degrees, seconds, m/s"]
    if mission.home is not None:
        h = mission.home
        lines.append(f"home: {{lat_deg: {h.lat_deg!r}, lon_deg: {h.lon_deg!r}, alt_amsl_m: {h.alt_amsl_m!r}}}")
    lines.append("items:")
    for item in mission.items:
        (key, body), = item_to_mapping(item).items()
        text = yaml.dump(body, Dumper=_FlowDumper, default_flow_style=True, sort_keys=False, width=1000).strip()
        lines.append(f"  - {key}: {text}")
    return "\n".join(lines) + "\n"


def save(path: str | Path, mission: MissionFile) -> None:
    Path(path).write_text(dumps(mission))
