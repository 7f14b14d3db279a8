"""QGroundControl ``.plan`` files (JSON, ``fileType: Plan``, mission version 2).

Each ``SimpleItem`` carries ``command``, ``frame``, ``autoContinue`` and seven ``params``
(JSON ``null`` for NaN); params 5–7 are latitude/longitude in degrees (or local metres) and
altitude. Complex items (surveys, corridor scans, structure scans) are refused: export them
from QGC as simple items first. ``plannedHomePosition`` [lat, lon, alt AMSL] is the file's
home. PX4 semantics: QGC's PX4 plugin sends no home item, so the items are the mission.

Written files open in QGroundControl and are read by MAVSDK's ``MissionRaw``
``import_qgroundcontrol_mission``. Lat/lon are written as ``x/1e7`` (shortest float repr),
so reading them back with ``round(deg·1e7)`` is exact.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import Any

from mission.formats.common import MissionFile, MissionFormatError, checked_item, renumber
from mission.geo import GeoPoint
from mission.mavlink_items import GLOBAL_FRAMES, Frame, MissionItem

_ALT_MODE: dict[int, int] = {Frame.GLOBAL: 2, Frame.GLOBAL_INT: 2, Frame.GLOBAL_RELATIVE_ALT: 1, Frame.GLOBAL_RELATIVE_ALT_INT: 1}


def _num(v: Any, where: str, source: str | None, nullable: bool = True) -> float:
    if v is None and nullable:
        return math.nan
    if isinstance(v, bool) or not isinstance(v, (int, float)):
        raise MissionFormatError(f"must be a number{' or null' if nullable else ''}, got {v!r}", source=source, key_path=where)
    return float(v)


def loads(text: str, source: str | None = None) -> MissionFile:
    try:
        data = json.loads(text)
    except json.JSONDecodeError as exc:
        raise MissionFormatError(f"JSON syntax error: {exc.msg}", source=source, line=exc.lineno) from None
    if not isinstance(data, dict) or data.get("fileType") != "Plan":
        raise MissionFormatError("not a QGroundControl plan (fileType must be 'Plan')", source=source, key_path="fileType")
    mission = data.get("mission")
    if not isinstance(mission, dict) or not isinstance(mission.get("items"), list):
        raise MissionFormatError("is required and must hold an 'items' list", source=source, key_path="mission")
    home = None
    hp = mission.get("plannedHomePosition")
    if hp is not None:
        if not (isinstance(hp, list) and len(hp) == 3):
            raise MissionFormatError("must be [lat, lon, alt]", source=source, key_path="mission.plannedHomePosition")
        lat, lon, alt = (_num(v, f"mission.plannedHomePosition[{i}]", source, nullable=False) for i, v in enumerate(hp))
        if not (lat == 0.0 and lon == 0.0):
            try:
                home = GeoPoint(lat_deg=lat, lon_deg=lon, alt_amsl_m=alt)
            except ValueError as exc:
                raise MissionFormatError(str(exc), source=source, key_path="mission.plannedHomePosition") from None
    items = [_item(raw, i, source) for i, raw in enumerate(mission["items"])]
    return MissionFile(items=renumber(items), home=home)


def _item(raw: Any, i: int, source: str | None) -> MissionItem:
    where = f"mission.items[{i}]"
    if not isinstance(raw, dict):
        raise MissionFormatError("must be an object", source=source, key_path=where)
    kind = raw.get("type")
    if kind != "SimpleItem":
        raise MissionFormatError(f"item type {kind!r} is not supported (only SimpleItem; convert complex items in QGC)",
                                 source=source, key_path=f"{where}.type")
    for key in ("command", "frame", "params"):
        if key not in raw:
            raise MissionFormatError("is required", source=source, key_path=f"{where}.{key}")
    params = raw["params"]
    if not (isinstance(params, list) and len(params) == 7):
        raise MissionFormatError("must be a list of 7 numbers or nulls", source=source, key_path=f"{where}.params")
    p = [_num(v, f"{where}.params[{k}]", source) for k, v in enumerate(params)]
    for key in ("command", "frame"):
        if isinstance(raw[key], bool) or not isinstance(raw[key], int):
            raise MissionFormatError(f"must be an integer, got {raw[key]!r}", source=source, key_path=f"{where}.{key}")
    auto = raw.get("autoContinue", True)
    if not isinstance(auto, bool):
        raise MissionFormatError("must be true or false", source=source, key_path=f"{where}.autoContinue")
    fields = dict(seq=i, frame=raw["frame"], command=raw["command"], current=0, autocontinue=1 if auto else 0,
                  param1=p[0], param2=p[1], param3=p[2], param4=p[3], x=p[4], y=p[5], z=p[6], mission_type=0)
    return checked_item(fields, int_encoded=False, source=source, line=None, key_path=where)


def _nan_to_null(v: float | None) -> float | None:
    return None if v is None or math.isnan(v) else v


def _xy(item: MissionItem) -> tuple[float, float]:
    if item.frame in GLOBAL_FRAMES:
        return item.x / 1e7, item.y / 1e7
    if item.frame == Frame.LOCAL_NED:
        return item.x / 1e4, item.y / 1e4
    return float(item.x), float(item.y)


def dumps(mission: MissionFile) -> str:
    items = []
    for k, it in enumerate(mission.items):
        x, y = _xy(it)
        items.append({
            "AMSLAltAboveTerrain": None,
            "Altitude": it.z if it.z is not None else 0,
            "AltitudeMode": _ALT_MODE.get(it.frame, 1),
            "autoContinue": bool(it.autocontinue),
            "command": it.command,
            "doJumpId": k + 1,
            "frame": it.frame,
            "params": [_nan_to_null(v) for v in (it.param1, it.param2, it.param3, it.param4)] + [x, y, it.z],
            "type": "SimpleItem",
        })
    h = mission.home
    plan = {
        "fileType": "Plan",
        "geoFence": {"circles": [], "polygons": [], "version": 2},
        "groundStation": "quadsitl",
        "mission": {
            "cruiseSpeed": 15,
            "firmwareType": 12,  # PX4
            "globalPlanAltitudeMode": 1,
            "hoverSpeed": 5,
            "items": items,
            "plannedHomePosition": [h.lat_deg, h.lon_deg, h.alt_amsl_m] if h else [0, 0, 0],
            "vehicleType": 2,  # quadrotor
            "version": 2,
        },
        "rallyPoints": {"points": [], "version": 2},
        "version": 1,
    }
    return json.dumps(plan, indent=4) + "\n"


def save(path: str | Path, mission: MissionFile) -> None:
    Path(path).write_text(dumps(mission))
