"""Time series of a flight as arrays: recorded cheaply during ``quadsitl fly``, saved as ``.npz``.

:class:`SeriesRecorder` is an observer (``es.add_observer(period_us, recorder)``) that keeps
references to the runtime's frozen state objects and turns them into arrays every
``chunk_rows`` calls (``quadsitl.log.sample``), so memory stays small on long runs and the
control loop pays a few list appends per sample.

:class:`FlightSeries` is what ``quadsitl report`` draws from, whichever file it came from
(``.npz`` here, ``.rrd`` and ``.tlog`` in ``quadsitl.log.readers``). Fields a source cannot
give are ``None``. Frames and units: NED, FRD, SI, radians; one row per sample, NaN where a
sample had no value (no reference yet, a signal the active controller does not publish).

``.npz`` layout: one array per field under its name, each signal as ``signal:<name>``, the
events as ``events_t_s`` / ``events_level`` / ``events_text``, and ``meta_json`` (a JSON
object: scenario, controller, metrics, whatever the caller passed).
"""

from __future__ import annotations

import dataclasses
import json
from collections.abc import Mapping
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np

from quadsitl.log.reference_polyline import reference_polyline
from quadsitl.log.sample import Batch, EventDetector, Record, capture, to_batch

ARRAY_FIELDS = (
    "pos_ned_m",
    "vel_ned_m_s",
    "euler_rad",
    "est_pos_ned_m",
    "est_vel_ned_m_s",
    "est_euler_rad",
    "ref_pos_ned_m",
    "ref_vel_ned_m_s",
    "ref_yaw_rad",
    "rotor_thrust_n",
    "cmd_thrust_n",
    "wind_ned_m_s",
    "reference_path_ned_m",
)


class SeriesFileError(ValueError):
    """A series file that cannot be read (missing, wrong format, inconsistent lengths)."""


@dataclass(slots=True, kw_only=True)
class FlightSeries:
    t_s: np.ndarray  # (n,) simulated seconds since boot
    pos_ned_m: np.ndarray | None = None  # (n, 3) true position
    vel_ned_m_s: np.ndarray | None = None
    euler_rad: np.ndarray | None = None  # (n, 3) roll, pitch, yaw
    est_pos_ned_m: np.ndarray | None = None
    est_vel_ned_m_s: np.ndarray | None = None
    est_euler_rad: np.ndarray | None = None
    ref_pos_ned_m: np.ndarray | None = None
    ref_vel_ned_m_s: np.ndarray | None = None
    ref_yaw_rad: np.ndarray | None = None  # (n,)
    rotor_thrust_n: np.ndarray | None = None  # (n, k)
    cmd_thrust_n: np.ndarray | None = None  # (n,)
    wind_ned_m_s: np.ndarray | None = None
    reference_path_ned_m: np.ndarray | None = None  # (m, 3) the whole reference, not per sample
    controller: np.ndarray | None = None  # (n,) str
    signals: dict[str, np.ndarray] = field(default_factory=dict)  # name → (n,)
    events: list[tuple[float, str, str]] = field(default_factory=list)  # (t_s, level, text)
    meta: dict[str, Any] = field(default_factory=dict)
    source: str = ""  # the file it was read from, for titles
    position_is_estimate: bool = False  # True from telemetry: pos_ned_m is what the vehicle believed

    def __len__(self) -> int:
        return int(self.t_s.shape[0])

    def signal(self, name: str) -> np.ndarray | None:
        return self.signals.get(name)


def series_from_batches(batches: list[Batch]) -> FlightSeries:
    """Concatenate batches (signals that appear in only some batches are NaN elsewhere)."""
    batches = [b for b in batches if len(b)]
    if not batches:
        return FlightSeries(t_s=np.zeros(0))

    def cat(name: str) -> np.ndarray:
        parts = [getattr(b, name) for b in batches]
        width = max(p.shape[1] for p in parts) if parts[0].ndim == 2 else None
        if width is not None:  # rotor count can only differ if a source changed: pad
            parts = [np.pad(p, ((0, 0), (0, width - p.shape[1])), constant_values=np.nan) for p in parts]
        return np.concatenate(parts)

    names: dict[str, None] = {}
    for b in batches:
        names.update(dict.fromkeys(b.signals))
    signals = {
        n: np.concatenate([b.signals.get(n, np.full(len(b), np.nan)) for b in batches]) for n in names
    }
    return FlightSeries(
        t_s=np.concatenate([b.t_s for b in batches]),
        **{f: cat(f) for f in ARRAY_FIELDS if f != "reference_path_ned_m"},
        controller=np.asarray([c for b in batches for c in b.controller], dtype=str),
        signals=signals,
    )


class SeriesRecorder:
    """Observer recording the flight as arrays; ``save(path)`` writes the ``.npz``."""

    def __init__(self, *, chunk_rows: int = 1000, reference_horizon_s: float | None = 120.0) -> None:
        self.chunk_rows = chunk_rows
        # sample the whole reference at the first call (None: don't; see log.reference)
        self.reference_horizon_s = reference_horizon_s
        self._records: list[Record] = []
        self._batches: list[Batch] = []
        self._events: list[tuple[float, str, str]] = []
        self.reference_path_ned_m: np.ndarray | None = None
        self._detector = EventDetector()

    def __call__(self, es: Any) -> None:
        if self.reference_path_ned_m is None and self.reference_horizon_s is not None:
            self.reference_path_ned_m = reference_polyline(es, horizon_s=self.reference_horizon_s)
            self.reference_horizon_s = None  # once
        self._records.append(capture(es))
        if len(self._records) >= self.chunk_rows:
            self._convert()

    def _convert(self) -> None:
        b = to_batch(self._records)
        self._records = []
        self._batches.append(b)
        self._events += [(t * 1e-6, lvl, text) for t, lvl, text in self._detector.events(b)]

    def attach(self, es: Any, period_us: int) -> SeriesRecorder:
        es.add_observer(period_us, self)
        return self

    def text(self, t_us: int, text: str, level: str = "INFO") -> None:
        """A text entry (STATUSTEXT, mode change), as the rerun logger's."""
        self._events.append((t_us * 1e-6, level.upper(), str(text)))

    def set_reference_path(self, points_ned_m: Any) -> None:
        self.reference_path_ned_m = np.asarray(points_ned_m, dtype=np.float64).reshape(-1, 3)

    def to_series(self, meta: Mapping[str, Any] | None = None) -> FlightSeries:
        if self._records:
            self._convert()
        s = series_from_batches(self._batches)
        s.events = sorted(self._events, key=lambda e: e[0])
        s.reference_path_ned_m = self.reference_path_ned_m
        s.meta = dict(meta or {})
        return s

    def save(self, path: str | Path, meta: Mapping[str, Any] | None = None) -> FlightSeries:
        s = self.to_series(meta)
        save_series(s, path)
        return s


def save_series(s: FlightSeries, path: str | Path) -> None:
    arrays: dict[str, np.ndarray] = {"t_s": s.t_s}
    for f in ARRAY_FIELDS:
        v = getattr(s, f)
        if v is not None:
            arrays[f] = np.asarray(v)
    if s.controller is not None:
        arrays["controller"] = np.asarray(s.controller, dtype=str)
    for name, v in s.signals.items():
        arrays[f"signal:{name}"] = v
    arrays["events_t_s"] = np.asarray([e[0] for e in s.events], dtype=np.float64)
    arrays["events_level"] = np.asarray([e[1] for e in s.events], dtype=str)
    arrays["events_text"] = np.asarray([e[2] for e in s.events], dtype=str)
    arrays["meta_json"] = np.asarray(json.dumps(finite_json(s.meta), default=_jsonable))
    path = Path(path)
    with path.open("wb") as fh:  # np.savez would append ".npz" to other suffixes
        np.savez_compressed(fh, **arrays)


def finite_json(o: Any) -> Any:
    """NaN/inf → None (JSON has no NaN), through dicts and lists."""
    if isinstance(o, float) and not np.isfinite(o):
        return None
    if isinstance(o, dict):
        return {k: finite_json(v) for k, v in o.items()}
    if isinstance(o, (list, tuple)):
        return [finite_json(v) for v in o]
    return o


def _jsonable(o: Any) -> Any:
    if dataclasses.is_dataclass(o) and not isinstance(o, type):
        return dataclasses.asdict(o)
    if isinstance(o, np.generic):
        return o.item()
    if isinstance(o, np.ndarray):
        return o.tolist()
    return getattr(o, "value", str(o))


def load_series(path: str | Path) -> FlightSeries:
    path = Path(path)
    try:
        data = np.load(path, allow_pickle=False)
    except (OSError, ValueError) as exc:
        raise SeriesFileError(f"{path}: not a readable .npz series ({exc})") from exc
    with data:
        if "t_s" not in data.files:
            raise SeriesFileError(f"{path}: no 't_s' array: not a quadsitl series file")
        t_s = data["t_s"]
        kw: dict[str, Any] = {}
        for f in ARRAY_FIELDS:
            if f in data.files:
                v = data[f]
                if f != "reference_path_ned_m" and v.shape[0] != t_s.shape[0]:
                    raise SeriesFileError(
                        f"{path}: {f!r} has {v.shape[0]} rows, 't_s' has {t_s.shape[0]}"
                    )
                kw[f] = v
        if "controller" in data.files:
            kw["controller"] = data["controller"]
        signals = {k[len("signal:") :]: data[k] for k in data.files if k.startswith("signal:")}
        events = []
        if "events_t_s" in data.files:
            events = list(
                zip(
                    data["events_t_s"].tolist(),
                    data["events_level"].tolist(),
                    data["events_text"].tolist(),
                    strict=True,
                )
            )
        meta = json.loads(str(data["meta_json"])) if "meta_json" in data.files else {}
    return FlightSeries(t_s=t_s, signals=signals, events=events, meta=meta, source=str(path), **kw)
