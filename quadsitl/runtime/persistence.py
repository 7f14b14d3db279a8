"""What survives a restart: parameters, the stored mission and the signing timestamps, as
JSON files in --state-dir.

Writes are atomic (temporary file in the same directory, fsync, rename, fsync of the
directory), so a crash leaves either the old file or the new one. A file that cannot be read
or validated gives a warning naming the file and what is wrong, and the defaults are used:
a corrupt state file never stops the daemon.

``DurableWriter`` does the writing on a worker thread, never on the event loop: the loop
submits a snapshot with a version; the newest snapshot per file wins (a flood of changes is
coalesced into at most one write per ``min_interval_s`` per file); ``completed()`` hands back
which version of which file is on disk, so what acknowledges it can be sent then, not before.
"""

from __future__ import annotations

import json
import math
import os
import tempfile
import threading
from collections.abc import Callable
from pathlib import Path
from typing import Any

from mission.mavlink_items import MissionItem, MissionItemError, item_from_wire, item_to_wire, validate_items
from quadsitl.params import ParamTable
from quadsitl.runtime.clock import monotonic_s

PARAMS_FILE = "params.json"
MISSION_FILE = "mission.json"
SIGNING_FILE = "signing.json"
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


def _read(path: Path) -> tuple[dict[str, Any] | None, str | None]:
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

    def save_params(self, values: ParamTable | dict[str, float]) -> None:
        mapping = values.to_mapping() if isinstance(values, ParamTable) else values
        atomic_write_json(self.dir / PARAMS_FILE, {"format": _FORMAT, "params": mapping})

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
                f: dict[str, Any] = {k: (math.nan if v is None else v) for k, v in fields.items()}
                items.append(item_from_wire(**f, int_encoded=True))
            validate_items(items)
        except (MissionItemError, TypeError, ValueError) as exc:
            return (), [f"{path}: {exc}; no mission loaded"]
        return tuple(items), []

    def save_mission(self, items: tuple[MissionItem, ...]) -> None:
        def clean(d: dict) -> dict:
            return {k: (None if isinstance(v, float) and math.isnan(v) else v) for k, v in d.items()}

        atomic_write_json(self.dir / MISSION_FILE, {"format": _FORMAT, "items": [clean(item_to_wire(it)) for it in items]})

    # ---------------------------------------------------------------- signing
    def load_signing(self) -> tuple[object | None, list[str]]:
        """The signing state last saved (``signing.Verifier.to_mapping``), or None."""
        data, warning = _read(self.dir / SIGNING_FILE)
        return (None if data is None else data.get("signing")), [warning] if warning else []

    def save_signing(self, mapping: dict) -> None:
        atomic_write_json(self.dir / SIGNING_FILE, {"format": _FORMAT, "signing": mapping})


class DurableWriter:
    """Atomic writes on a worker thread, coalesced per file, completions reported by version."""

    def __init__(self, min_interval_s: float = 0.25, on_done: Callable[[], None] | None = None) -> None:
        self.min_interval_s = min_interval_s
        self.on_done = on_done  # called on the worker thread (use a thread-safe wake-up)
        self._pending: dict[str, tuple[int, Callable[[], None]]] = {}
        self._done: list[tuple[str, int, str | None]] = []
        self._last_write: dict[str, float] = {}
        self._cv = threading.Condition()
        self._closing = False
        self.writes = 0
        self.submitted = 0
        self._thread = threading.Thread(target=self._run, name="quadsitl-store", daemon=True)
        self._thread.start()

    def submit(self, name: str, version: int, write: Callable[[], None]) -> None:
        """Write ``version`` of ``name`` with ``write()`` (it must capture an immutable snapshot)."""
        with self._cv:
            self.submitted += 1
            self._pending[name] = (version, write)
            self._cv.notify()

    def completed(self) -> list[tuple[str, int, str | None]]:
        """(name, version, error or None) of every write finished since the last call."""
        with self._cv:
            done, self._done = self._done, []
        return done

    def busy(self) -> bool:
        with self._cv:
            return bool(self._pending)

    def _next(self) -> tuple[str, int, Callable[[], None]] | None:
        """With the lock held: a due write, else None after waiting for one."""
        now = monotonic_s()
        wait = None
        for name, (version, write) in self._pending.items():
            due = self._last_write.get(name, -1e9) + self.min_interval_s
            if due <= now or self._closing:
                del self._pending[name]
                return name, version, write
            wait = due - now if wait is None else min(wait, due - now)
        if not self._closing:
            self._cv.wait(wait)
        return None

    def _run(self) -> None:
        while True:
            with self._cv:
                if self._closing and not self._pending:
                    return
                job = self._next()
            if job is None:
                continue
            name, version, write = job
            error = None
            try:
                write()
            except Exception as exc:  # noqa: BLE001 - reported, never allowed to kill the writer
                error = f"{type(exc).__name__}: {exc}"
            with self._cv:
                self._last_write[name] = monotonic_s()
                self.writes += 1
                self._done.append((name, version, error))
            if self.on_done is not None:
                try:
                    self.on_done()
                except RuntimeError:
                    pass  # the loop it wakes has closed (shutting down): nothing left to wake

    def close(self, timeout_s: float = 10.0) -> None:
        """Write what is pending (without waiting out the interval), then stop."""
        with self._cv:
            self._closing = True
            self._cv.notify()
        self._thread.join(timeout_s)
