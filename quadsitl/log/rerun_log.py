"""Rerun recording of a flight: live to a viewer, to an ``.rrd`` file, or both.

The logger is an observer the runtime calls at a decimated rate
(``es.add_observer(period_us, logger)``). Each call only keeps references to the frozen state
objects (see ``quadsitl.log.sample``); every ``max_rows`` calls (or every ``max_latency_s`` of
wall time when a viewer watches live) the block is turned into arrays and sent column-wise
with ``RecordingStream.send_columns``, so rerun costs the control loop a few list appends per
logged sample and one batched send per block. With ``threaded=True`` (live viewing: opening
a gRPC sink waits up to 5 s for a viewer) the conversion and sends run on a worker thread
behind a bounded queue, and batches are dropped, counted, rather than the loop waiting.

Scene: the world is NED, shown as it is (``ViewCoordinates.RIGHT_HAND_Z_DOWN``, so up is up);
the vehicle entity carries the pose (translation ``pos_ned_m``, rotation ``q_ned_frd``, which
maps body FRD to NED, i.e. rerun's parent-from-child) and the airframe is drawn in FRD from
the rotor positions of the vehicle model or profile.

Entities (``rerun_layout.ENTITIES`` lists them; ``quadsitl report`` reads them back):

- ``/world/home`` N and E arrows, 1 m; ``/world/vehicle`` pose;
  ``/world/vehicle/airframe/{arms,rotors,marker}`` static (rotors ccw blue, cw orange);
  ``/world/vehicle/thrust`` one arrow per rotor, one arm long at the rotor's max thrust
- ``/world/trail`` flown path; ``/world/reference/trail`` path of the reference;
  ``/world/reference/path`` the whole reference (``quadsitl.log.reference_polyline``, sampled from
  what the first observer call sees, or given with :meth:`RerunLogger.set_reference_path`);
  ``/world/reference/target`` the point steered to; ``/world/wind`` wind arrow at the vehicle
- ``/plots/position/{north,east,down}``, ``/plots/velocity/{north,east,down}``:
  [estimate, reference, truth]; ``/plots/attitude_deg/{roll,pitch}``: [estimate, truth],
  ``/plots/attitude_deg/yaw``: [estimate, reference, truth] (degrees: display only; truth
  last so that it is drawn on top)
- ``/plots/error``: [along-track, transverse, norm] in metres
- ``/plots/thrust/rotors``: one series per rotor; ``/plots/thrust/total``: [actual, commanded]
- ``/plots/signals/<name>``: the controller's ``ControlOutput.signals`` (GPI v_*, u; TFL ξ, η)
- ``/plots/wind``: [north, east, down] m/s
- ``/events``: mode changes, STATUSTEXT, controller/status changes, liftoff/touchdown
- ``/meta``: a JSON document of run facts (scenario, metrics) given to ``close(meta=...)``

Timelines: ``sim_time`` (duration since boot) and ``wall_time`` (timestamp).
"""

from __future__ import annotations

import json
import os
import queue
import threading
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from quadsitl.log.reference_polyline import reference_polyline
from quadsitl.log.rerun_layout import (
    _ROTOR_COLORS,
    APPLICATION_ID,
    AXES,
    Airframe,
    _family,
    airframe_from,
    default_blueprint,
    log_static_scene,
)
from quadsitl.log.sample import Batch, EventDetector, Record, capture, to_batch, tracking_errors
from quadsitl.log.series import finite_json
from quadsitl.runtime.clock import monotonic_s, unix_time_s


def open_recording(
    *,
    rrd_path: str | Path | None = None,
    live: bool = False,
    url: str | None = None,
    spawn: bool | None = None,
    recording_id: str | None = None,
) -> rr.RecordingStream:
    """A recording stream with its sinks: an ``.rrd`` file, a live viewer, or both.

    Live: connect to ``url`` (default: a viewer on 127.0.0.1:9876); ``spawn=None`` spawns a
    local viewer when a display exists, ``True`` always, ``False`` never.
    """
    rec = rr.RecordingStream(APPLICATION_ID, recording_id=recording_id)
    sinks: list[Any] = []
    if live:
        if spawn is None:
            spawn = bool(os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY"))
        if spawn and url is None:
            rec.spawn(connect=False)
        sinks.append(rr.GrpcSink(url) if url else rr.GrpcSink())
    if rrd_path is not None:
        sinks.append(rr.FileSink(str(rrd_path)))
    if sinks:
        rec.set_sinks(*sinks)
    return rec


class RerunLogger:
    """Observer that records a flight to rerun in batches.

    Call it with the ``EmbeddedSim`` (``logger(es)``) at the logging rate; call :meth:`text` /
    :meth:`mode` for STATUSTEXT and mode changes, :meth:`close` at the end.

    ``threaded=True`` (what live viewing uses) moves every rerun call — opening the sinks
    (a gRPC connection waits up to 5 s for a viewer that is not there), array conversion,
    sends, closing — to a worker thread fed through a bounded queue: the caller only appends
    and enqueues, and if the worker falls behind whole batches are dropped (counted in
    ``dropped_rows``) rather than the control loop waiting. ``rec`` may then be a
    zero-argument factory, called on the worker.
    """

    def __init__(
        self,
        rec: rr.RecordingStream | Callable[[], rr.RecordingStream],
        *,
        airframe: Airframe | None = None,
        max_rows: int = 250,
        max_latency_s: float | None = None,
        trail_points: int = 4000,
        blueprint: rrb.Blueprint | None = None,
        reference_horizon_s: float | None = 120.0,
        threaded: bool = False,
        max_queue: int = 64,
    ) -> None:
        # draw the whole reference from what the first observer call sees (None: don't)
        self.reference_horizon_s = reference_horizon_s
        self._reference_drawn = reference_horizon_s is None
        self.airframe = airframe
        self.max_rows = max_rows
        self.max_latency_s = max_latency_s
        self.trail_points = trail_points
        self._records: list[Record] = []
        self._texts: list[tuple[int, float, str, str]] = []
        self._trail: list[np.ndarray] = []
        self._ref_trail: list[np.ndarray] = []
        self._signal_names: set[str] = set()
        self._last_flush_wall = monotonic_s()
        self._detector = EventDetector()
        self._mode = ""
        self._tangent: np.ndarray | None = None
        self.rows_sent = 0
        self.dropped_rows = 0
        self._rotor_names_sent = False
        self._closed = False
        self._queue: queue.Queue | None = None
        self._worker: threading.Thread | None = None
        self.rec: rr.RecordingStream | None = None
        self._blueprint_given = blueprint is not None
        bp = blueprint or default_blueprint()
        if threaded:
            self._queue = queue.Queue(maxsize=max_queue)
            self._worker = threading.Thread(
                target=self._work, args=(rec, bp), name="rerun-logger", daemon=True
            )
            self._worker.start()
        else:
            self.rec = rec if isinstance(rec, rr.RecordingStream) else rec()
            log_static_scene(self.rec, bp, self.airframe)

    # ------------------------------------------------------------------ runtime hooks

    def __call__(self, es: Any) -> None:
        if not self._reference_drawn:
            self._reference_drawn = True
            pts = reference_polyline(es, horizon_s=self.reference_horizon_s or 120.0)
            if pts is not None and len(pts) > 1:
                self.set_reference_path(pts)
        self._records.append(capture(es))
        if len(self._records) >= self.max_rows or (
            self.max_latency_s is not None
            and monotonic_s() - self._last_flush_wall >= self.max_latency_s
        ):
            self.flush()

    def attach(self, es: Any, period_us: int) -> RerunLogger:
        es.add_observer(period_us, self)
        return self

    def text(self, t_us: int, text: str, level: str = "INFO") -> None:
        """A text entry (STATUSTEXT, operator action): ``level`` is a rerun TextLogLevel name."""
        self._texts.append((int(t_us), unix_time_s(), str(text), level.upper()))

    def mode(self, t_us: int, mode: str) -> None:
        """A flight-mode change (the daemon's commander) as an event; repeats are dropped."""
        if mode != self._mode:
            self._mode = mode
            self.text(t_us, f"mode: {mode}", "INFO")

    def set_reference_path(self, points_ned_m: Sequence[Sequence[float]]) -> None:
        """The whole reference (trajectory or path sampled densely), drawn static."""
        self._reference_drawn = True
        pts = np.asarray(points_ned_m, dtype=np.float64).reshape(-1, 3)
        self._submit(lambda: self._log_reference(pts))

    def set_meta(self, meta: dict[str, Any]) -> None:
        """Run facts (scenario, controller, metrics) as a static JSON document at ``/meta``,
        which ``quadsitl report`` shows in its titles and summary."""
        doc = json.dumps(finite_json(meta), sort_keys=True, default=_jsonable)
        name = meta.get("scenario")
        self._submit(lambda: self._log_meta(doc, name if isinstance(name, str) else ""))

    def flush(self) -> None:
        """Hand what is buffered to rerun (on the worker when threaded)."""
        records, self._records = self._records, []
        texts, self._texts = self._texts, []
        self._last_flush_wall = monotonic_s()
        if records:
            # the texts go in the same chunk as the events the batch detects: the viewer's
            # text view mixes up rows of equal time that come from different chunks
            if not self._submit(lambda: self._send(to_batch(records), texts)):
                self.dropped_rows += len(records)
                self._submit(lambda: self._send_texts(texts))
        elif texts:
            self._submit(lambda: self._send_texts(texts))

    def close(self, meta: dict[str, Any] | None = None, *, timeout_s: float = 15.0) -> None:
        """Send what is buffered (and ``meta``, see :meth:`set_meta`), then finalise the sinks
        (an ``.rrd`` gets its footer). Bounded: a viewer that never answers costs ``timeout_s``."""
        if self._closed:
            return
        self.flush()
        if meta is not None:
            self.set_meta(meta)
        self._closed = True
        if self._worker is not None:
            self._queue.put(None)  # blocking put: the stop marker must not be dropped
            self._worker.join(timeout=timeout_s)
        else:
            self._finish()

    def _submit(self, job: Callable[[], None]) -> bool:
        if self._queue is None:
            job()
            return True
        try:
            self._queue.put_nowait(job)
        except queue.Full:
            return False
        return True

    def _work(self, rec: Any, blueprint: rrb.Blueprint) -> None:
        self.rec = rec if isinstance(rec, rr.RecordingStream) else rec()
        log_static_scene(self.rec, blueprint, self.airframe)
        while (job := self._queue.get()) is not None:
            job()
        self._finish()

    def _finish(self) -> None:
        try:
            self.rec.flush(timeout_sec=5.0)
        except RuntimeError:
            pass  # a live viewer that went away: what it missed is lost, the .rrd is not
        self.rec.disconnect()

    def _log_reference(self, pts: np.ndarray) -> None:
        self.rec.log(
            "/world/reference/path",
            rr.LineStrips3D([pts], colors=[(200, 200, 200)], radii=[-1.0]),  # < 0: UI points
            static=True,
        )

    def _log_meta(self, doc: str, name: str) -> None:
        self.rec.log("/meta", rr.TextDocument(doc, media_type=rr.MediaType.TEXT), static=True)
        if name:
            self.rec.send_recording_name(name)

    def __enter__(self) -> RerunLogger:
        return self

    def __exit__(self, *exc: object) -> None:
        self.close()

    # ------------------------------------------------------------------ internals

    def _indexes(self, t_us: np.ndarray, wall_s: np.ndarray) -> list[rr.TimeColumn]:
        # integer µs, so sim_time is exact (float seconds would land a hair off the tick)
        return [
            rr.TimeColumn("sim_time", duration=np.asarray(t_us, dtype=np.int64).astype("timedelta64[us]")),
            rr.TimeColumn("wall_time", timestamp=wall_s),
        ]

    def _scalars(self, path: str, idx: list[rr.TimeColumn], values: np.ndarray) -> None:
        self.rec.send_columns(path, indexes=idx, columns=rr.Scalars.columns(scalars=values))

    def _send(self, b: Batch, texts: list[tuple[int, float, str, str]] = ()) -> None:
        rec, n = self.rec, len(b)
        idx = self._indexes(b.t_us, b.wall_s)
        quat_xyzw = b.q_ned_frd[:, [1, 2, 3, 0]]
        rec.send_columns(
            "/world/vehicle",
            indexes=idx,
            columns=rr.Transform3D.columns(translation=b.pos_ned_m, quaternion=quat_xyzw),
        )
        self._send_scene(b, idx)
        for i, a in enumerate(AXES):
            self._scalars(
                f"/plots/position/{a}",
                idx,
                np.c_[b.est_pos_ned_m[:, i], b.ref_pos_ned_m[:, i], b.pos_ned_m[:, i]],
            )
            self._scalars(
                f"/plots/velocity/{a}",
                idx,
                np.c_[b.est_vel_ned_m_s[:, i], b.ref_vel_ned_m_s[:, i], b.vel_ned_m_s[:, i]],
            )
        deg, est_deg = np.degrees(b.euler_rad), np.degrees(b.est_euler_rad)
        self._scalars("/plots/attitude_deg/roll", idx, np.c_[est_deg[:, 0], deg[:, 0]])
        self._scalars("/plots/attitude_deg/pitch", idx, np.c_[est_deg[:, 1], deg[:, 1]])
        self._scalars(
            "/plots/attitude_deg/yaw", idx, np.c_[est_deg[:, 2], np.degrees(b.ref_yaw_rad), deg[:, 2]]
        )
        along, transverse, norm, self._tangent = tracking_errors(
            b.pos_ned_m, b.ref_pos_ned_m, b.ref_vel_ned_m_s, prev_tangent=self._tangent
        )
        self._scalars("/plots/error", idx, np.c_[along, transverse, norm])
        k = b.rotor_thrust_n.shape[1]
        if k:
            if not self._rotor_names_sent:
                self._rotor_names_sent = True
                rec.log(
                    "/plots/thrust/rotors",
                    rr.SeriesLines(
                        names=[f"rotor {i + 1}" for i in range(k)],
                        colors=[_ROTOR_COLORS[i % len(_ROTOR_COLORS)] for i in range(k)],
                    ),
                    static=True,
                )
            self._scalars("/plots/thrust/rotors", idx, b.rotor_thrust_n)
        self._scalars(
            "/plots/thrust/total", idx, np.c_[np.nansum(b.rotor_thrust_n, axis=1), b.cmd_thrust_n]
        )
        self._scalars("/plots/wind", idx, b.wind_ned_m_s)
        new = [n for n, v in b.signals.items() if n not in self._signal_names and np.isfinite(v).any()]
        if new:
            self._new_signals(new)
        for name, values in b.signals.items():
            ok = np.isfinite(values)
            if ok.any():
                self._scalars(
                    f"/plots/signals/{rr.escape_entity_path_part(name)}",
                    self._indexes(b.t_us[ok], b.wall_s[ok]),
                    values[ok],
                )
        # changes seen in the data go out with the batch (on the same thread as the batch)
        wall = float(b.wall_s[-1]) if n else unix_time_s()
        entries = [(t, wall, text, level) for t, level, text in self._detector.events(b)]
        entries += texts
        if entries:
            self._send_texts(entries)
        self.rows_sent += n

    def _new_signals(self, names: list[str]) -> None:
        """Name and colour new signal series (a reference and its signal must not share a
        colour), and lay the controller tab out by signal family once the names are known."""
        families_before = {_family(n) for n in self._signal_names}
        self._signal_names.update(names)
        for name in names:
            family = sorted(n for n in self._signal_names if _family(n) == _family(name))
            color = _ROTOR_COLORS[family.index(name) % len(_ROTOR_COLORS)]
            if name.endswith("_ref") or "_ref_" in name:
                color = _ROTOR_COLORS[3]  # references in red, as in the other plots
            self.rec.log(
                f"/plots/signals/{rr.escape_entity_path_part(name)}",
                rr.SeriesLines(names=[name], colors=[color]),
                static=True,
            )
        if not self._blueprint_given and {_family(n) for n in self._signal_names} != families_before:
            self.rec.send_blueprint(default_blueprint(sorted(self._signal_names)))

    def _send_scene(self, b: Batch, idx: list[rr.TimeColumn]) -> None:
        rec, n = self.rec, len(b)
        af = self.airframe
        if af is not None and b.rotor_thrust_n.shape[1] == len(af.rotor_pos_frd_m):
            k = len(af.rotor_pos_frd_m)
            # FRD −z is up: an arrow one arm long at max thrust; the origins (the hubs) are
            # static, logged once in _log_airframe, so each row carries only the vectors
            up = -np.nan_to_num(b.rotor_thrust_n.reshape(-1)) / af.max_thrust_n * af.arm_m
            vectors = np.c_[np.zeros(n * k), np.zeros(n * k), up]
            rec.send_columns(
                "/world/vehicle/thrust",
                indexes=idx,
                columns=rr.Arrows3D.columns(vectors=vectors).partition([k] * n),
            )
        rec.send_columns(
            "/world/wind",
            indexes=idx,
            columns=rr.Arrows3D.columns(origins=b.pos_ned_m, vectors=0.2 * b.wind_ned_m_s),
        )
        have_ref = np.isfinite(b.ref_pos_ned_m).all(axis=1)
        if have_ref.any():
            rec.send_columns(
                "/world/reference/target",
                indexes=self._indexes(b.t_us[have_ref], b.wall_s[have_ref]),
                columns=rr.Points3D.columns(positions=b.ref_pos_ned_m[have_ref]),
            )
            self._ref_trail.append(b.ref_pos_ned_m[have_ref])
        self._trail.append(b.pos_ned_m)
        last = self._indexes(b.t_us[-1:], b.wall_s[-1:])
        for path, parts, color in (
            ("/world/trail", self._trail, (31, 119, 180)),
            ("/world/reference/trail", self._ref_trail, (214, 39, 40)),
        ):
            if not parts:
                continue
            pts = np.concatenate(parts)
            if len(pts) > self.trail_points:  # keep the newest, drop every other older point
                pts = pts[-self.trail_points :]
            parts[:] = [pts]
            rec.send_columns(
                path,
                indexes=last,
                columns=rr.LineStrips3D.columns(strips=[pts], colors=[color], radii=[-1.5]),
            )

    def _send_texts(self, texts: list[tuple[int, float, str, str]]) -> None:
        texts = sorted(texts, key=lambda e: e[0])
        t_us = np.asarray([t[0] for t in texts], dtype=np.int64)
        wall = np.asarray([t[1] for t in texts])
        self.rec.send_columns(
            "/events",
            indexes=self._indexes(t_us, wall),
            columns=rr.TextLog.columns(text=[t[2] for t in texts], level=[t[3] for t in texts]),
        )

    @property
    def signal_names(self) -> tuple[str, ...]:
        return tuple(sorted(self._signal_names))


def daemon_logger(model, es, *, rrd_path: Path | None, live: bool, url: str | None) -> RerunLogger:
    """The daemon's recording of the embedded simulator ``es`` (to ``rrd_path``, or live to a
    viewer). The recording is opened by the logger: on its worker thread when live, since
    connecting to an absent viewer blocks for seconds and must not stall the loop."""
    try:
        af = airframe_from(model)
    except Exception:  # noqa: BLE001 - a vehicle without a drawable airframe is still recorded
        af = None
    logger = RerunLogger(lambda: open_recording(rrd_path=rrd_path, live=live, url=url), airframe=af,
                         threaded=live, max_latency_s=0.2 if live else 1.0)
    logger.attach(es, 20_000)
    return logger


def _jsonable(o: Any) -> Any:
    return getattr(o, "value", str(o))


def rerun_observer(
    *,
    rrd_path: str | Path | None = None,
    live: bool = False,
    url: str | None = None,
    vehicle: Any = None,
    live_latency_s: float = 0.2,
    max_rows: int = 250,
    reference_horizon_s: float | None = 120.0,
) -> RerunLogger:
    """The logger ``quadsitl fly --rrd`` / ``quadsitl up --rerun`` attach with ``es.add_observer``."""
    def rec() -> rr.RecordingStream:
        return open_recording(rrd_path=rrd_path, live=live, url=url)

    return RerunLogger(
        rec,
        threaded=live,
        airframe=airframe_from(vehicle) if vehicle is not None else None,
        max_rows=max_rows,
        max_latency_s=live_latency_s if live else None,
        reference_horizon_s=reference_horizon_s,
    )
