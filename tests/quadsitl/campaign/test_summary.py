"""Summary statistics and figures of campaign rows (hand-made rows, known answers)."""

from __future__ import annotations

from pathlib import Path

import pytest

from quadsitl.campaign.plots import plot_part
from quadsitl.campaign.summary import summarise, summary_markdown


def _row(sample: int, ctrl: str, err: float | None, status: str = "ok", **values) -> dict:
    return {"part": "p", "sample": sample, "controller": ctrl, "status": status,
            "rms_pos_err_m": err, "max_pos_err_m": None if err is None else 2 * err, **values}


ROWS = [
    _row(0, "pid", 0.10, wind=1.0, tilt=5.0), _row(0, "gpi", 0.05, wind=1.0, tilt=5.0),
    _row(1, "pid", 0.20, wind=2.0, tilt=10.0), _row(1, "gpi", 0.40, wind=2.0, tilt=10.0),
    _row(2, "pid", 0.30, wind=3.0, tilt=20.0), _row(2, "gpi", None, "crashed", wind=3.0, tilt=20.0),
    _row(3, "pid", None, "crashed", wind=4.0, tilt=25.0), _row(3, "gpi", 0.20, wind=4.0, tilt=25.0),
]


def test_summary_counts_crashes_percentiles_and_the_paired_comparison() -> None:
    pid, gpi = summarise(ROWS, {"p": ["pid", "gpi"]})
    assert pid["crash_rate"] == 0.25 and gpi["crash_rate"] == 0.25
    assert pid["rms_pos_err_m"]["p50"] == pytest.approx(0.20)
    assert pid["rms_pos_err_m"]["worst"] == pytest.approx(0.30)
    assert gpi["max_pos_err_m"]["worst"] == pytest.approx(0.80)
    # gpi wins sample 0, loses 1, loses 2 (it crashed), wins 3 (the pid crashed)
    assert gpi["vs"] == "pid" and gpi["pairs"] == 4 and gpi["win_rate"] == pytest.approx(0.5)
    assert gpi["median_ratio"] == pytest.approx(1.25)  # median of 0.5 and 2.0, both flew
    assert "vs" not in pid
    text = summary_markdown([pid, gpi])
    assert "| p | gpi | 4 | 25% (1 crashed, 0 errors)" in text and "| pid | 50% | 1.25 |" in text


def test_a_flown_pair_without_an_error_to_compare_is_not_counted() -> None:
    # flights shorter than their metrics window fly "ok" with no error (None); the campaign
    # once failed on them after flying every row (None < None)
    rows = [*ROWS, _row(4, "pid", None), _row(4, "gpi", None), _row(5, "pid", 0.1), _row(5, "gpi", float("nan"))]
    _, gpi = summarise(rows, {"p": ["pid", "gpi"]})
    assert gpi["pairs"] == 4 and gpi["win_rate"] == pytest.approx(0.5) and gpi["median_ratio"] == pytest.approx(1.25)


def test_figures_are_written(tmp_path: Path) -> None:
    written = plot_part(ROWS, "p", ["pid", "gpi"], tmp_path, ("wind", "tilt"))
    assert sorted(w.name for w in written) == ["cdf_p.png", "map_p.png", "paired_p.png"]
    assert all(w.stat().st_size > 5000 for w in written)
