"""The .npz series, the report built from it (and from a .tlog), the progress bar."""

from __future__ import annotations

import io
import math

import matplotlib.image as mpimg
import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mavlink2

from firmware_sim.rotations import quat_from_euler, quat_to_euler
from quadsitl.cli import report as cli_report
from quadsitl.log.figures import metrics, plot_fig3
from quadsitl.log.progress import progress_bar
from quadsitl.log.readers import RecordingError, load_any
from quadsitl.log.sample import euler_from_quats, tracking_errors
from quadsitl.log.series import SeriesRecorder, load_series
from quadsitl.log.tlog import TlogWriter

from .conftest import ALONG_M, TRANSVERSE_M, reference

PERIOD_US = 20_000


def main(argv: list[str]) -> int:
    """`quadsitl report ...` through its own parser (the dispatcher imports every command)."""
    import argparse

    parser = argparse.ArgumentParser(prog="quadsitl")
    cli_report.add_parser(parser.add_subparsers(dest="command", required=True))
    args = parser.parse_args(argv)
    return args.func(args)
FIGURES = ("path3d.png", "position_errors.png", "tfl_fig3.png", "thrust.png", "attitude.png", "summary.png")


def _series_file(tmp_path, fake_es, *, seconds=4.0):
    rec = SeriesRecorder(chunk_rows=37)  # odd chunking: batches must join seamlessly
    fake_es.add_observer(PERIOD_US, rec)
    fake_es.run_until(int(seconds * 1e6))
    rec.text(fake_es.t_us, "landed", "info")
    path = tmp_path / "run.npz"
    rec.save(path, meta={"scenario": "synthetic-circle", "metrics": {"rms_pos_err_m": 0.112}})
    return path


def test_series_round_trip_keeps_arrays_signals_events_meta(tmp_path, fake_es):
    s = load_series(_series_file(tmp_path, fake_es))
    n = 200
    assert len(s) == n and s.pos_ned_m.shape == (n, 3) and s.rotor_thrust_n.shape == (n, 4)
    np.testing.assert_allclose(s.t_s, np.arange(n) * 0.02, atol=1e-12)
    np.testing.assert_allclose(s.ref_pos_ned_m[77], reference(77 * 0.02).pos_ned_m)
    assert set(s.signals) >= {"eta12_speed_m_s", "eta12_ref_m_s", "eta21_yaw_rad", "eta21_ref_rad"}
    assert s.meta["scenario"] == "synthetic-circle"
    assert s.controller.tolist() == ["tfl"] * n
    assert (4.0, "INFO", "landed") in s.events
    assert any(text == "liftoff" for _, _, text in s.events)


def test_report_writes_every_figure_from_a_series(tmp_path, fake_es, capsys):
    src = _series_file(tmp_path, fake_es)
    out = tmp_path / "report"
    assert main(["report", str(src), "--out", str(out)]) == 0
    printed = capsys.readouterr().out.split()
    for name in FIGURES:
        assert str(out / name) in printed
        img = mpimg.imread(out / name)
        # a real picture: more than a blank canvas (several distinct colours drawn)
        sample = (img[::4, ::4, :3] * 255).astype(np.uint32)
        colours = np.unique(sample[..., 0] << 16 | sample[..., 1] << 8 | sample[..., 2])
        assert img.shape[0] > 300 and len(colours) > 20
    md = (out / "summary.md").read_text()
    assert "transverse error RMS / max | 0.100 / 0.100 m" in md
    assert "fly: rms_pos_err_m | 0.112" in md


def test_metrics_match_the_synthetic_flight(tmp_path, fake_es):
    s = load_series(_series_file(tmp_path, fake_es))
    rows = dict(metrics(s))
    expected_norm = math.hypot(TRANSVERSE_M, ALONG_M)
    assert rows["position error RMS / max / final"] == f"{expected_norm:.3f} / {expected_norm:.3f} / {expected_norm:.3f} m"
    assert rows["along-track error RMS / max"] == f"{abs(ALONG_M):.3f} / {abs(ALONG_M):.3f} m"


def test_plot_fig3_for_fly_from_a_recorder(tmp_path, fake_es):
    rec = SeriesRecorder()
    fake_es.add_observer(PERIOD_US, rec)
    fake_es.run_until(2_000_000)
    assert plot_fig3(rec, tmp_path / "fig3.png") == tmp_path / "fig3.png"
    assert mpimg.imread(tmp_path / "fig3.png").shape[0] > 300


def test_report_from_a_tlog(tmp_path, capsys):
    # Given a telemetry log of a 5 s straight line at 1 m/s north with a 0.2 m east offset
    mav = mavlink2.MAVLink(None, srcSystem=1, srcComponent=1)
    path = tmp_path / "flight.tlog"
    with TlogWriter(path, thread=False) as w:
        auto_mission = (4 << 16) | (4 << 24)  # PX4 custom_mode: AUTO.MISSION
        w.write(mavlink2.MAVLink_heartbeat_message(2, 12, 129, auto_mission, 4, 3).pack(mav))
        w.write(mavlink2.MAVLink_statustext_message(6, b"Mission started", 0, 0).pack(mav))
        for k in range(251):
            ms, x = 20 * k, 0.02 * k
            w.write(mavlink2.MAVLink_local_position_ned_message(ms, x, 0.2, -2.0, 1.0, 0.0, 0.0).pack(mav))
            w.write(mavlink2.MAVLink_attitude_message(ms, 0.0, -0.05, 0.0, 0.0, 0.0, 0.0).pack(mav))
            if k <= 200:  # the target stream stops at 4 s (landed): no reference after 5 s
                w.write(
                    mavlink2.MAVLink_position_target_local_ned_message(
                        ms, 1, 0, x, 0.0, -2.0, 1.0, 0.0, 0.0, 0, 0, 0, 0.0, 0.0
                    ).pack(mav)
                )
    s = load_any(path)
    assert len(s) == 251 and s.position_is_estimate
    assert s.events[0][2] == "mode AUTO.MISSION, armed" and s.events[1][2] == "Mission started"
    _, transverse, _, _ = tracking_errors(s.pos_ned_m, s.ref_pos_ned_m, s.ref_vel_ned_m_s)
    np.testing.assert_allclose(transverse[:251 - 1 - 49], 0.2, atol=1e-6)  # held ≤ 1 s after 4 s
    assert np.isnan(s.ref_pos_ned_m[s.t_s > 5.0 + 1e-9]).all()
    assert main(["report", str(path), "--out", str(tmp_path / "r")]) == 0
    assert (tmp_path / "r" / "path3d.png").is_file() and (tmp_path / "r" / "position_errors.png").is_file()


def test_fly_json_without_series_says_how_to_get_one(tmp_path, capsys):
    (tmp_path / "run.json").write_text('{"metrics": {}}')
    with pytest.raises(RecordingError, match="--series"):
        load_any(tmp_path / "run.json")
    assert main(["report", str(tmp_path / "run.json"), "--out", str(tmp_path / "r")]) == 2
    assert "--series" in capsys.readouterr().err


def test_vectorised_euler_matches_the_scalar_helper():
    rng = np.random.default_rng(3)
    angles = rng.uniform([-3, -1.5, -3], [3, 1.5, 3], size=(50, 3))
    q = np.array([quat_from_euler(*a) for a in angles])
    np.testing.assert_allclose(euler_from_quats(q), np.array([quat_to_euler(tuple(x)) for x in q]), atol=1e-12)


class _Tty(io.StringIO):
    def isatty(self) -> bool:
        return True


def test_progress_bar_draws_on_a_terminal_and_stays_silent_when_piped():
    piped = io.StringIO()
    bar = progress_bar(10.0, unit="s", stream=piped)
    bar.update(5.0)
    bar.close()
    assert piped.getvalue() == ""
    tty = _Tty()
    bar = progress_bar(10.0, unit="s", stream=tty, mininterval=0.0)
    bar.update(5.0)
    mid = tty.getvalue()
    bar.update(5.0)
    bar.close()
    out = tty.getvalue()
    assert " 50%" in mid and "100%" in out and out.endswith("\n")


def test_fly_json_with_its_series_beside_it_is_reported(tmp_path, fake_es):
    src = _series_file(tmp_path, fake_es)  # run.npz
    (tmp_path / "run.json").write_text('{"scenario": "synthetic-circle", "rms_speed_err_m_s": 0.25}')
    s = load_any(tmp_path / "run.json")
    assert len(s) == len(load_series(src))
    assert dict(metrics(s))["fly: rms_speed_err_m_s"] == "0.25"
