"""Mission files, told apart by extension: ``.yaml``/``.yml`` ours, ``.plan`` QGroundControl,
``.waypoints``/``.txt`` QGC WPL 110. ``load_mission(path)`` / ``save_mission(path, mission)``."""

from __future__ import annotations

from pathlib import Path

from mission.formats import qgc_plan, qgc_wpl, yaml_format
from mission.formats.common import MissionFile, MissionFormatError

FORMATS = {".yaml": yaml_format, ".yml": yaml_format, ".plan": qgc_plan, ".waypoints": qgc_wpl, ".txt": qgc_wpl}


def _module(path: str | Path):
    ext = Path(path).suffix.lower()
    mod = FORMATS.get(ext)
    if mod is None:
        raise MissionFormatError(f"unknown mission file extension {ext!r} (use {', '.join(FORMATS)})", source=str(path))
    return mod


def load_mission(path: str | Path) -> MissionFile:
    mod = _module(path)
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise MissionFormatError(f"cannot read file: {exc.strerror}", source=str(p)) from None
    except UnicodeDecodeError as exc:
        raise MissionFormatError(f"not UTF-8 text (byte {exc.start})", source=str(p)) from None
    return mod.loads(text, str(p))


def save_mission(path: str | Path, mission: MissionFile) -> None:
    _module(path).save(path, mission)


__all__ = ["FORMATS", "MissionFile", "MissionFormatError", "load_mission", "save_mission"]
