"""Read a flight back as a :class:`~quadsitl.log.series.FlightSeries` from any recording.

- ``.npz``  the series ``quadsitl fly --series`` saved (``series.load_series``)
- ``.rrd``  a rerun recording made by ``quadsitl.log.rerun_log`` — read with rerun's own
  reader, ``rerun.chunk.RrdReader`` (rerun-sdk 0.41), chunk by chunk as Arrow record batches
- ``.tlog`` a telemetry log: LOCAL_POSITION_NED is the time base; ATTITUDE,
  POSITION_TARGET_LOCAL_NED and NAMED_VALUE_FLOAT are held (zero-order) onto it; STATUSTEXT
  and HEARTBEAT mode changes become events. Times are the messages' ``time_boot_ms``
  (simulated time since boot), not the tlog stamps (wall clock).
- ``.json`` what ``quadsitl fly --json`` wrote: its metrics, plus the series file it names
  (``"series"`` key) or the ``.npz`` of the same stem beside it.
"""

from __future__ import annotations

import json
import math
from collections import Counter, defaultdict
from pathlib import Path
from typing import Any

import numpy as np

from quadsitl.log.series import FlightSeries, SeriesFileError, load_series
from quadsitl.log.tlog import TlogError, read_tlog


class RecordingError(ValueError):
    """A recording ``quadsitl report`` cannot use: unknown type, unreadable, or empty."""


def load_any(path: str | Path) -> FlightSeries:
    path = Path(path)
    if not path.is_file():
        raise RecordingError(f"{path}: no such file")
    suffix = path.suffix.lower()
    try:
        if suffix == ".npz":
            return load_series(path)
        if suffix == ".rrd":
            return read_rrd(path)
        if suffix == ".tlog":
            return read_tlog_series(path)
        if suffix == ".json":
            return read_fly_json(path)
    except (SeriesFileError, TlogError) as exc:
        raise RecordingError(str(exc)) from exc
    raise RecordingError(f"{path}: unknown recording type {suffix!r} (.npz, .rrd, .tlog, .json)")


# ------------------------------------------------------------------------------------ rrd


def _scalar_rows(column: Any) -> np.ndarray:
    """A ``list<double>`` Arrow column with m values per row → (n, m) array."""
    import pyarrow as pa

    if isinstance(column, pa.ChunkedArray):
        column = column.combine_chunks()
    lengths = column.value_lengths().to_numpy(zero_copy_only=False)
    flat = column.flatten().to_numpy(zero_copy_only=False).astype(np.float64)
    m = int(lengths.max()) if len(lengths) else 0
    if len(lengths) and (lengths == m).all():
        return flat.reshape(len(lengths), m)
    out = np.full((len(lengths), m), np.nan)
    offsets = np.concatenate([[0], np.cumsum(lengths)])
    for i, (a, b) in enumerate(zip(offsets[:-1], offsets[1:], strict=True)):
        out[i, : b - a] = flat[a:b]
    return out


def rrd_entities(path: str | Path) -> dict[str, dict[str, Any]]:
    """Per entity: rows, static or not, timelines, components — what a test checks."""
    from rerun.chunk import RrdReader

    out: dict[str, dict[str, Any]] = {}
    for chunk in RrdReader(path).stream():
        e = out.setdefault(
            chunk.entity_path, {"rows": 0, "static_rows": 0, "timelines": set(), "components": set()}
        )
        if chunk.is_static:
            e["static_rows"] += chunk.num_rows
        else:
            e["rows"] += chunk.num_rows
        e["timelines"].update(chunk.timeline_names)
        rb = chunk.to_record_batch()
        e["components"].update(n for n in rb.schema.names if ":" in n)
    return out


def _rrd_columns(path: Path) -> tuple[dict[str, list], dict[str, list]]:
    """Temporal rows per entity as (sim_time_ns, {component: values}) and static components."""
    from rerun.chunk import RrdReader

    try:
        chunks = list(RrdReader(path).stream())
    except Exception as exc:  # the binding raises its own error types for non-rrd files
        raise RecordingError(f"{path}: not a readable .rrd ({exc})") from exc
    temporal: dict[str, list] = defaultdict(list)
    static: dict[str, list] = defaultdict(list)
    for chunk in chunks:
        rb = chunk.to_record_batch()
        comps = {n: rb.column(n) for n in rb.schema.names if ":" in n}
        if chunk.is_static:
            static[chunk.entity_path].append(comps)
        elif "sim_time" in rb.schema.names:
            import pyarrow as pa

            t_ns = rb.column("sim_time").cast(pa.int64()).to_numpy(zero_copy_only=False)
            temporal[chunk.entity_path].append((t_ns, comps))
    return temporal, static


def read_rrd(path: str | Path) -> FlightSeries:
    path = Path(path)
    temporal, static = _rrd_columns(path)

    def scalars(entity: str) -> tuple[np.ndarray, np.ndarray] | None:
        parts = [(t, _scalar_rows(c["Scalars:scalars"])) for t, c in temporal.get(entity, []) if "Scalars:scalars" in c]
        if not parts:
            return None
        t = np.concatenate([p[0] for p in parts])
        v = np.concatenate([p[1] for p in parts]) if parts[0][1].size else np.zeros((len(t), 0))
        order = np.argsort(t, kind="stable")
        return t[order], v[order]

    base = scalars("/plots/position/north")
    if base is None:
        raise RecordingError(f"{path}: no /plots/position/north: not a quadsitl recording")
    t_ns = base[0]

    def on_base(entity: str, width: int | None = None) -> np.ndarray | None:
        got = scalars(entity)
        if got is None:
            return None
        t, v = got
        out = np.full((len(t_ns), v.shape[1] if width is None else width), np.nan)
        i = np.searchsorted(t, t_ns)
        ok = (i < len(t)) & (t[np.minimum(i, len(t) - 1)] == t_ns)
        out[ok, : v.shape[1]] = v[i[ok]]
        return out

    pos = [on_base(f"/plots/position/{a}", 3) for a in ("north", "east", "down")]
    vel = [on_base(f"/plots/velocity/{a}", 3) for a in ("north", "east", "down")]
    att = [on_base(f"/plots/attitude_deg/{a}") for a in ("roll", "pitch", "yaw")]
    total = on_base("/plots/thrust/total")
    s = FlightSeries(
        t_s=t_ns * 1e-9,
        # columns as rerun_log writes them: [estimate, reference, truth]
        pos_ned_m=np.stack([p[:, 2] for p in pos], axis=1),
        ref_pos_ned_m=np.stack([p[:, 1] for p in pos], axis=1),
        est_pos_ned_m=np.stack([p[:, 0] for p in pos], axis=1),
        vel_ned_m_s=np.stack([p[:, 2] for p in vel], axis=1) if all(v is not None for v in vel) else None,
        ref_vel_ned_m_s=np.stack([p[:, 1] for p in vel], axis=1) if all(v is not None for v in vel) else None,
        est_vel_ned_m_s=np.stack([p[:, 0] for p in vel], axis=1) if all(v is not None for v in vel) else None,
        rotor_thrust_n=on_base("/plots/thrust/rotors"),
        cmd_thrust_n=total[:, 1] if total is not None and total.shape[1] > 1 else None,
        wind_ned_m_s=on_base("/plots/wind"),
        source=str(path),
    )
    if all(a is not None for a in att):
        s.euler_rad = np.radians(np.stack([att[0][:, -1], att[1][:, -1], att[2][:, -1]], axis=1))
        s.est_euler_rad = np.radians(np.stack([att[0][:, 0], att[1][:, 0], att[2][:, 0]], axis=1))
        s.ref_yaw_rad = np.radians(att[2][:, 1])
    for entity in temporal:
        if entity.startswith("/plots/signals/"):
            v = on_base(entity, 1)
            if v is not None:
                s.signals[entity.rsplit("/", 1)[1]] = v[:, 0]
    for t, c in temporal.get("/events", []):
        texts = c.get("TextLog:text")
        levels = c.get("TextLog:level")
        if texts is None:
            continue
        texts = texts.flatten().to_pylist() if hasattr(texts, "flatten") else texts.to_pylist()
        levels = levels.flatten().to_pylist() if levels is not None else ["INFO"] * len(texts)
        s.events.extend(zip((t * 1e-9).tolist(), levels, texts, strict=True))
    s.events.sort(key=lambda e: e[0])
    s.controller = _controller_from_events(s.t_s, s.events)
    for comps in static.get("/meta", []):
        doc = comps.get("TextDocument:text")
        if doc is not None:
            try:
                s.meta = json.loads(doc.flatten().to_pylist()[0] if hasattr(doc, "flatten") else doc.to_pylist()[0])
            except (ValueError, IndexError, TypeError):
                pass  # a hand-made recording with other text at /meta: no meta, still a report
    for comps in static.get("/world/reference/path", []):
        strips = comps.get("LineStrips3D:strips")
        if strips is not None:
            pts = strips.flatten().flatten().to_pylist()
            s.reference_path_ned_m = np.asarray(pts, dtype=np.float64).reshape(-1, 3)
    return s


def _controller_from_events(t_s: np.ndarray, events: list[tuple[float, str, str]]) -> np.ndarray | None:
    """Which controller flew each sample, from the logger's "controller: NAME" entries."""
    switches = [(t, text.split(":", 1)[1].strip()) for t, _, text in events if text.startswith("controller: ")]
    if not switches:
        return None
    out = np.full(len(t_s), "", dtype=object)
    for t, name in switches:
        out[t_s >= t - 1e-9] = name
    return out.astype(str)


# ----------------------------------------------------------------------------------- tlog


def _hold(
    t_src: np.ndarray, v_src: np.ndarray, t_dst: np.ndarray, max_age_s: float = math.inf
) -> np.ndarray:
    """Zero-order hold of samples (t_src, v_src) onto t_dst; NaN before the first sample and
    where the latest sample is older than ``max_age_s`` (a stream that stopped)."""
    out = np.full((len(t_dst),) + v_src.shape[1:], np.nan)
    if len(t_src) == 0:
        return out
    i = np.searchsorted(t_src, t_dst, side="right") - 1
    ok = i >= 0
    ok[ok] &= (t_dst[ok] - t_src[i[ok]]) <= max_age_s
    out[ok] = v_src[i[ok]]
    return out


# PX4's custom_mode: main mode in bits 16-23, sub mode (of AUTO) in bits 24-31
PX4_MAIN_MODES = {1: "MANUAL", 2: "ALTCTL", 3: "POSCTL", 4: "AUTO", 5: "ACRO", 6: "OFFBOARD",
                  7: "STABILIZED", 8: "RATTITUDE"}
PX4_AUTO_MODES = {1: "READY", 2: "TAKEOFF", 3: "LOITER", 4: "MISSION", 5: "RTL", 6: "LAND",
                  8: "FOLLOW_TARGET", 9: "PRECLAND"}


def px4_mode_name(custom_mode: int) -> str:
    main = (custom_mode >> 16) & 0xFF
    sub = (custom_mode >> 24) & 0xFF
    name = PX4_MAIN_MODES.get(main, f"{custom_mode:#x}")
    if main == 4 and sub in PX4_AUTO_MODES:
        name += "." + PX4_AUTO_MODES[sub]
    return name


TARGET_MAX_AGE_S = 1.0


def read_tlog_series(path: str | Path) -> FlightSeries:
    path = Path(path)
    msgs = list(read_tlog(path))
    counts = Counter(m.get_srcSystem() for _, m in msgs if m.get_type() == "LOCAL_POSITION_NED")
    if not counts:
        raise RecordingError(f"{path}: no LOCAL_POSITION_NED: nothing to plot")
    vehicle = counts.most_common(1)[0][0]
    rows: dict[str, list] = defaultdict(list)
    named: dict[str, list] = defaultdict(list)
    events: list[tuple[float, str, str]] = []
    last_mode: tuple[int, int] | None = None
    last_t = 0.0
    levels = {0: "CRITICAL", 1: "CRITICAL", 2: "CRITICAL", 3: "ERROR", 4: "WARN", 5: "INFO", 6: "INFO", 7: "DEBUG"}
    for _, m in msgs:
        if m.get_srcSystem() != vehicle:
            continue
        kind = m.get_type()
        if hasattr(m, "time_boot_ms"):
            last_t = m.time_boot_ms * 1e-3
        if kind == "LOCAL_POSITION_NED":
            rows[kind].append((last_t, m.x, m.y, m.z, m.vx, m.vy, m.vz))
        elif kind == "ATTITUDE":
            rows[kind].append((last_t, m.roll, m.pitch, m.yaw))
        elif kind == "POSITION_TARGET_LOCAL_NED":
            rows[kind].append((last_t, m.x, m.y, m.z, m.vx, m.vy, m.vz, m.yaw))
        elif kind == "NAMED_VALUE_FLOAT":
            name = m.name.decode() if isinstance(m.name, bytes) else m.name
            named[name.rstrip("\x00")].append((last_t, m.value))
        elif kind == "STATUSTEXT":
            text = m.text.decode(errors="replace") if isinstance(m.text, bytes) else m.text
            events.append((last_t, levels.get(m.severity, "INFO"), text.rstrip("\x00")))
        elif kind == "HEARTBEAT" and m.autopilot != 8:  # 8: MAV_AUTOPILOT_INVALID (a GCS)
            mode = (m.base_mode & 0x80, m.custom_mode)
            if mode != last_mode:
                armed = "armed" if m.base_mode & 0x80 else "disarmed"
                name = px4_mode_name(m.custom_mode) if m.autopilot == 12 else f"{m.custom_mode:#x}"
                events.append((last_t, "INFO", f"mode {name}, {armed}"))
                last_mode = mode
    lp = np.asarray(sorted(rows["LOCAL_POSITION_NED"]), dtype=np.float64)
    t = lp[:, 0]
    # telemetry carries the vehicle's estimate, not the truth
    s = FlightSeries(
        t_s=t, pos_ned_m=lp[:, 1:4], vel_ned_m_s=lp[:, 4:7], events=sorted(events, key=lambda e: e[0]),
        source=str(path), position_is_estimate=True,
    )
    if rows["ATTITUDE"]:
        att = np.asarray(sorted(rows["ATTITUDE"]), dtype=np.float64)
        s.euler_rad = _hold(att[:, 0], att[:, 1:4], t)
    if rows["POSITION_TARGET_LOCAL_NED"]:
        tg = np.asarray(sorted(rows["POSITION_TARGET_LOCAL_NED"]), dtype=np.float64)
        # a target stream that stopped (landed, disarmed) is no reference any more
        s.ref_pos_ned_m = _hold(tg[:, 0], tg[:, 1:4], t, TARGET_MAX_AGE_S)
        s.ref_vel_ned_m_s = _hold(tg[:, 0], tg[:, 4:7], t, TARGET_MAX_AGE_S)
        s.ref_yaw_rad = _hold(tg[:, 0], tg[:, 7], t, TARGET_MAX_AGE_S)
    for name, vals in named.items():
        a = np.asarray(sorted(vals), dtype=np.float64)
        s.signals[name] = _hold(a[:, 0], a[:, 1], t)
    return s


# ----------------------------------------------------------------------------------- json


def read_fly_json(path: Path) -> FlightSeries:
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError) as exc:
        raise RecordingError(f"{path}: not readable JSON ({exc})") from exc
    candidates = []
    if isinstance(doc, dict) and isinstance(doc.get("series"), str):
        candidates.append(path.parent / doc["series"])
    candidates.append(path.with_suffix(".npz"))
    for c in candidates:
        if c.is_file():
            s = load_series(c)
            s.meta = {**s.meta, "fly_json": doc}
            return s
    raise RecordingError(
        f"{path}: the fly summary holds no time series; run `quadsitl fly ... --series "
        f"{path.with_suffix('.npz').name}` to save them and report on that"
    )
