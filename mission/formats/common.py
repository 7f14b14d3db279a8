"""What every mission file format shares: the loaded mission, the error type, item checks."""

from __future__ import annotations

import math
from dataclasses import dataclass

from mission.geo import GeoPoint
from mission.mavlink_items import MissionItem, MissionItemError, item_from_wire


class MissionFormatError(ValueError):
    """A mission file is wrong; says which file, where (line and/or key path) and why."""

    def __init__(self, reason: str, *, source: str | None = None, line: int | None = None,
                 key_path: str | None = None) -> None:
        self.reason = reason
        self.source = source
        self.line = line
        self.key_path = key_path
        where = ":".join(str(p) for p in (source, line) if p is not None)
        path = f"{key_path}: " if key_path else ""
        super().__init__(f"{where + ': ' if where else ''}{path}{reason}")


@dataclass(frozen=True, slots=True, kw_only=True)
class MissionFile:
    """A mission as files carry it: the items (seq 0 is flown) and, if the file says, home."""

    items: tuple[MissionItem, ...]
    home: GeoPoint | None = None
    notes: tuple[str, ...] = ()  # what the reader did that the user should know


def checked_item(fields: dict, *, int_encoded: bool, source: str | None, line: int | None,
                 key_path: str | None) -> MissionItem:
    """``item_from_wire`` with its error turned into a MissionFormatError naming the place."""
    try:
        return item_from_wire(**fields, int_encoded=int_encoded)
    except MissionItemError as exc:
        raise MissionFormatError(f"{exc.reason} ({exc.result.name})", source=source, line=line,
                                 key_path=key_path) from None
    except (TypeError, ValueError, OverflowError) as exc:
        raise MissionFormatError(f"bad item: {exc}", source=source, line=line, key_path=key_path) from None


def nan_to_none(v: float | None) -> float | None:
    return None if v is None or (isinstance(v, float) and math.isnan(v)) else v


def renumber(items: list[MissionItem]) -> tuple[MissionItem, ...]:
    """Items with seq 0..n−1 and ``current`` set on seq 0 only (as MAVSDK sends them)."""
    out = []
    for i, it in enumerate(items):
        fields = {f: getattr(it, f) for f in MissionItem.__slots__}
        fields.update(seq=i, current=1 if i == 0 else 0)
        out.append(MissionItem(**fields))
    return tuple(out)


def to_global(mission: MissionFile, home: GeoPoint) -> MissionFile:
    """LOCAL_NED items (metres from home) as GLOBAL_RELATIVE_ALT_INT lat/lon about ``home``.

    For ground stations that read every non-MISSION frame as degrees (QGroundControl, and
    MAVSDK's ``.plan`` import, which multiplies params 5/6 by 1e7 whatever the frame).
    """
    from mission.geo import geodetic_from_ned
    from mission.mavlink_items import Frame

    out = []
    for it in mission.items:
        if it.frame != Frame.LOCAL_NED:
            out.append(it)
            continue
        n, e, d = it.local_ned_m
        lat, lon, _ = geodetic_from_ned((n, e, 0.0), home)
        fields = {f: getattr(it, f) for f in MissionItem.__slots__}
        fields.update(frame=int(Frame.GLOBAL_RELATIVE_ALT_INT), x=round(lat * 1e7), y=round(lon * 1e7),
                      z=None if it.z is None else -d)
        out.append(MissionItem(**fields))
    return MissionFile(items=tuple(out), home=home, notes=mission.notes)


def local_items(mission: MissionFile) -> list[int]:
    from mission.mavlink_items import Frame

    return [it.seq for it in mission.items if it.frame == Frame.LOCAL_NED]
