"""What survives a restart: parameters and the stored mission, as JSON files in --state-dir.

Writes are atomic (temporary file in the same directory, fsync, rename, fsync of the
directory), so a crash leaves either the old file or the new one. A file that cannot be read
or validated gives a warning naming the file and what is wrong, and the defaults are used:
a corrupt state file never stops the daemon.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
from pathlib import Path

from mission.mavlink_items import MissionItem, MissionItemError, item_from_wire, item_to_wire, validate_items
from quadsitl.params import ParamTable

PARAMS_FILE = "params.json"
MISSION_FILE = "mission.json"
_FORMAT = 1


def atomic_write_json(path: Path, data: object) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(prefix=f".{path.name}.", suffix=".tmp", dir=path.parent)
    try:
        with os.fdopen(fd, "w", encoding="utf-8") as fh:
            json.dump(data, fh, indent=1, sort_keys=True)
            fh.flush()
            os.fsync(fh.fileno())
        os.replace(tmp, path)
    except BaseException:
        try:
            os.unlink(tmp)
        except OSError:
            pass
        raise
    try:
        dfd = os.open(path.parent, os.O_RDONLY)
        try:
            os.fsync(dfd)
        finally:
            os.close(dfd)
    except OSError:
        pass  # not every filesystem lets a directory be fsynced


def _read(path: Path) -> tuple[object | None, str | None]:
    if not path.exists():
        return None, None
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, UnicodeDecodeError, json.JSONDecodeError) as exc:
        return None, f"{path}: unreadable ({exc}); using defaults"
    if not isinstance(data, dict) or data.get("format") != _FORMAT:
        return None, f"{path}: not a quadsitl state file (format {_FORMAT}); using defaults"
    return data, None


class StateStore:
    def __init__(self, directory: str | Path) -> None:
        self.dir = Path(directory)

    # ---------------------------------------------------------------- params
    def load_params(self, table: ParamTable) -> list[str]:
        path = self.dir / PARAMS_FILE
        data, warning = _read(path)
        if data is None:
            return [warning] if warning else []
        values = data.get("params")
        if not isinstance(values, dict):
            return [f"{path}: 'params' must be a mapping; using defaults"]
        return [f"{path}: {w}" for w in table.load_mapping(values)]

    def save_params(self, table: ParamTable) -> None:
        atomic_write_json(self.dir / PARAMS_FILE, {"format": _FORMAT, "params": table.to_mapping()})

    # ---------------------------------------------------------------- mission
    def load_mission(self) -> tuple[tuple[MissionItem, ...], list[str]]:
        path = self.dir / MISSION_FILE
        data, warning = _read(path)
        if data is None:
            return (), [warning] if warning else []
        raw = data.get("items")
        if not isinstance(raw, list):
            return (), [f"{path}: 'items' must be a list; no mission loaded"]
        items = []
        try:
            for i, fields in enumerate(raw):
                if not isinstance(fields, dict):
                    raise MissionItemError(1, f"item {i} is not a mapping")
                f = {k: (math.nan if v is None else v) for k, v in fields.items()}
                items.append(item_from_wire(**f, int_encoded=True))
            validate_items(items)
        except (MissionItemError, TypeError, ValueError) as exc:
            return (), [f"{path}: {exc}; no mission loaded"]
        return tuple(items), []

    def save_mission(self, items: tuple[MissionItem, ...]) -> None:
        def clean(d: dict) -> dict:
            return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()}

        atomic_write_json(self.dir / MISSION_FILE, {"format": _FORMAT, "items": [clean(item_to_wire(it)) for it in items]})
