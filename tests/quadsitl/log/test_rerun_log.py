"""The rerun recording, read back with rerun's own reader (rerun.chunk.RrdReader, 0.41)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from rerun.chunk import RrdReader

from quadsitl.log.readers import read_rrd, rrd_entities
from quadsitl.log.rerun_layout import ENTITIES
from quadsitl.log.rerun_log import RerunLogger, airframe_from, open_recording

from .conftest import ALONG_M, EST_OFFSET_M, EST_ROLL_RAD, TRANSVERSE_M, reference, truth_pos

PERIOD_US = 20_000  # 50 Hz logging
DURATION_US = 3_000_000


def _record(tmp_path, fake_es, fake_model, *, max_rows=64):
    path = tmp_path / "flight.rrd"
    rec = open_recording(rrd_path=path, recording_id="test-flight")
    logger = RerunLogger(rec, airframe=airframe_from(fake_model), max_rows=max_rows)
    fake_es.add_observer(PERIOD_US, logger)
    fake_es.run_until(DURATION_US // 2)
    logger.mode(fake_es.t_us, "OFFBOARD")
    logger.text(fake_es.t_us, "TFL engaged", "info")
    fake_es.run_until(DURATION_US)
    logger.close()
    return path, logger


def test_entities_and_row_counts_match_the_logging_rate(tmp_path, fake_es, fake_model):
    # Given a 3 s flight logged at 50 Hz in batches of 64 rows
    path, logger = _record(tmp_path, fake_es, fake_model)
    rows = DURATION_US // PERIOD_US  # observers fire at t = 0, 20 ms, ..., 2.98 s
    # When rerun's reader reads the file
    reader = RrdReader(path)
    (store,) = reader.recordings()
    assert store.application_id == "quadsitl" and store.recording_id == "test-flight"
    assert reader.blueprints(), "a default blueprint is in the file"
    ents = rrd_entities(path)
    # Then every documented entity is there, per-sample ones with one row per logged sample
    missing = [e for e in ENTITIES if e not in ents]
    assert missing == []
    per_sample = [e for e in ENTITIES if e.startswith("/plots/") or e in (
        "/world/vehicle", "/world/vehicle/thrust", "/world/wind", "/world/reference/target")]
    assert {e: ents[e]["rows"] for e in per_sample} == {e: rows for e in per_sample}
    assert logger.rows_sent == rows
    for name in ("eta12_speed_m_s", "eta12_ref_m_s", "eta21_yaw_rad", "eta21_ref_rad"):
        assert ents[f"/plots/signals/{name}"]["rows"] == rows
    # the trails are re-sent once per batch
    assert ents["/world/trail"]["rows"] == math.ceil(rows / 64)
    assert ents["/world/vehicle/airframe/arms"]["static_rows"] == 1
    assert {"sim_time", "wall_time"} <= ents["/plots/position/north"]["timelines"]
    assert "Transform3D:quaternion" in ents["/world/vehicle"]["components"]


def test_sim_time_is_exact_and_values_round_trip(tmp_path, fake_es, fake_model):
    path, _ = _record(tmp_path, fake_es, fake_model)
    s = read_rrd(path)
    t_expected = np.arange(0, DURATION_US, PERIOD_US) * 1e-6
    np.testing.assert_allclose(s.t_s, t_expected, rtol=0, atol=1e-12)
    truth = np.array([truth_pos(t) for t in t_expected])
    ref = np.array([reference(t).pos_ned_m for t in t_expected])
    np.testing.assert_allclose(s.pos_ned_m, truth, atol=1e-12)
    np.testing.assert_allclose(s.ref_pos_ned_m, ref, atol=1e-12)
    np.testing.assert_allclose(s.est_pos_ned_m - s.pos_ned_m, [[EST_OFFSET_M, 0, 0]] * len(s), atol=1e-12)
    np.testing.assert_allclose(s.est_vel_ned_m_s - s.vel_ned_m_s, [[0, 0, EST_OFFSET_M]] * len(s), atol=1e-12)
    np.testing.assert_allclose(s.euler_rad[:, 0], 0.05, atol=1e-12)
    np.testing.assert_allclose(s.est_euler_rad[:, 0], 0.05 + EST_ROLL_RAD, atol=1e-12)
    np.testing.assert_allclose(s.ref_yaw_rad, 0.1 * np.sin(t_expected), atol=1e-12)
    np.testing.assert_allclose(s.signals["eta12_speed_m_s"], 1.0 - 0.01 * t_expected, atol=1e-12)
    # The logged along-track/transverse errors are the fixture's, exactly
    (chunks,) = [list(RrdReader(path).stream().filter(content="/plots/error"))]
    err = np.concatenate(
        [np.asarray(c.to_record_batch().column("Scalars:scalars").to_pylist()) for c in chunks if not c.is_static]
    )
    np.testing.assert_allclose(err[:, 0], ALONG_M, atol=1e-9)
    np.testing.assert_allclose(err[:, 1], TRANSVERSE_M, atol=1e-9)


def test_events_carry_mode_statustext_and_detected_changes(tmp_path, fake_es, fake_model):
    path, _ = _record(tmp_path, fake_es, fake_model)
    events = read_rrd(path).events
    texts = [(round(t, 6), lvl, text) for t, lvl, text in events]
    assert (0.0, "INFO", "controller: tfl") in texts
    assert (0.1, "INFO", "liftoff") in texts
    assert (1.0, "WARN", "control status: saturated (rotor limit)") in texts
    assert (1.5, "INFO", "mode: OFFBOARD") in texts
    assert (1.5, "INFO", "TFL engaged") in texts


def test_live_latency_flushes_before_the_batch_fills(tmp_path, fake_es, fake_model):
    # A live viewer must not wait for 250 rows: with max_latency_s=0 every call sends
    rec = open_recording(rrd_path=tmp_path / "live.rrd")
    logger = RerunLogger(rec, max_rows=10_000, max_latency_s=0.0)
    fake_es.add_observer(PERIOD_US, logger)
    fake_es.run_until(10 * PERIOD_US)
    assert logger.rows_sent == 10
    logger.close()


def test_unreadable_or_unknown_recording_is_a_clear_error(tmp_path):
    from quadsitl.log.readers import RecordingError, load_any

    p = tmp_path / "x.rrd"
    p.write_bytes(b"not an rrd at all")
    with pytest.raises(RecordingError):
        load_any(p)
    with pytest.raises(RecordingError, match="unknown recording type"):
        (tmp_path / "nope.txt").write_text("x")
        load_any(tmp_path / "nope.txt")


def test_meta_and_reference_path_round_trip(tmp_path, fake_es, fake_model):
    rec = open_recording(rrd_path=tmp_path / "m.rrd")
    logger = RerunLogger(rec, airframe=airframe_from(fake_model))
    path = [reference(0.1 * k).pos_ned_m for k in range(130)]
    logger.set_reference_path(path)
    fake_es.add_observer(PERIOD_US, logger)
    fake_es.run_until(200_000)
    logger.close(meta={"scenario": "circle", "rms_pos_err_m": 0.11, "max_pos_err_m": float("nan")})
    s = read_rrd(tmp_path / "m.rrd")
    assert s.meta == {"scenario": "circle", "rms_pos_err_m": 0.11, "max_pos_err_m": None}
    np.testing.assert_allclose(s.reference_path_ned_m, np.asarray(path), atol=1e-6)  # float32 on the wire


def test_threaded_logger_never_blocks_the_caller_and_counts_what_it_drops(tmp_path, fake_es):
    # Given a sink that takes "forever" to open (a live viewer that is not there) and a
    # two-batch queue
    import threading
    import time

    opened = threading.Event()

    def slow_recording():
        opened.wait(timeout=10.0)
        return open_recording(rrd_path=tmp_path / "t.rrd")

    logger = RerunLogger(slow_recording, threaded=True, max_rows=10, max_queue=2)
    fake_es.add_observer(PERIOD_US, logger)
    # When the flight logs 100 rows (10 batches) while the sink is still opening
    t0 = time.perf_counter()
    fake_es.run_until(100 * PERIOD_US)
    elapsed = time.perf_counter() - t0
    # Then the caller was not held up, and the batches that did not fit were dropped, counted
    assert elapsed < 2.0
    assert logger.dropped_rows >= 70  # at most the queue's 2 batches (+1 being taken) kept
    opened.set()
    logger.close()
    ents = rrd_entities(tmp_path / "t.rrd")
    assert ents["/plots/position/north"]["rows"] == logger.rows_sent == 100 - logger.dropped_rows


def test_threaded_logger_records_the_same_rows_as_the_synchronous_one(tmp_path, fake_es, fake_model):
    logger = RerunLogger(
        lambda: open_recording(rrd_path=tmp_path / "w.rrd"), airframe=airframe_from(fake_model),
        threaded=True, max_rows=32,
    )
    fake_es.add_observer(PERIOD_US, logger)
    fake_es.run_until(DURATION_US)
    logger.text(fake_es.t_us, "bye")
    logger.close(meta={"scenario": "threaded"})
    assert logger.dropped_rows == 0
    s = read_rrd(tmp_path / "w.rrd")
    assert len(s) == DURATION_US // PERIOD_US and s.meta["scenario"] == "threaded"
    assert any(text == "bye" for _, _, text in s.events)
    assert any(text == "liftoff" for _, _, text in s.events)
