"""``quadsitl mission validate|convert`` (no vehicle) and the example missions."""

from __future__ import annotations

from pathlib import Path

import pytest

from mission.formats import load_mission
from quadsitl.cli import main

EXAMPLES = Path(__file__).resolve().parents[3] / "mission" / "examples" / "missions"
NAMES = ["square.yaml", "helix.yaml", "tfl-paper.yaml", "spline-loop.yaml", "circle.yaml", "waypoints.yaml", "splines.yaml"]


@pytest.mark.parametrize("name", NAMES)
def test_example_missions_validate(name, capsys):
    assert main(["mission", "validate", str(EXAMPLES / name)]) == 0
    out = capsys.readouterr().out
    assert "flyable" in out and "peak thrust" in out and "duration" in out


def test_validate_reports_a_slow_down(tmp_path, capsys):
    f = tmp_path / "fast.yaml"
    f.write_text("items:\n  - takeoff: {alt_m: 3}\n  - circle: {ned_m: [0, 0], alt_m: 3, radius_m: 1.5}\n")
    assert main(["mission", "validate", str(f), "--cruise", "9"]) == 0
    assert "too fast for curvature" in capsys.readouterr().out


def test_validate_refuses_an_unflyable_mission(tmp_path, capsys):
    f = tmp_path / "bad.yaml"
    f.write_text("items:\n  - controller: {name: gpi}\n  - circle: {ned_m: [0, 0], alt_m: 3, radius_m: 2}\n")
    assert main(["mission", "validate", str(f)]) == 1
    assert "NOT FLYABLE" in capsys.readouterr().out


def test_bad_file_gives_an_error_naming_the_place(tmp_path, capsys):
    f = tmp_path / "bad.yaml"
    f.write_text("items:\n  - waypoint: {ned_m: [1, 2], alt_m: 3, hold_s: -2}\n")
    assert main(["mission", "validate", str(f)]) == 2
    err = capsys.readouterr().err
    assert "bad.yaml:2: items[0].waypoint" in err and "hold" in err


def test_a_file_that_is_not_text_is_refused_with_exit_2(tmp_path, capsys):
    f = tmp_path / "bin.yaml"
    f.write_bytes(b"items: \xff\n")
    assert main(["mission", "validate", str(f)]) == 2
    assert "bin.yaml: not UTF-8 text" in capsys.readouterr().err


@pytest.mark.parametrize("ext", [".plan", ".waypoints", ".txt", ".yaml"])
def test_convert_round_trips_the_examples(tmp_path, ext):
    for name in NAMES:
        src = EXAMPLES / name
        out = tmp_path / f"{src.stem}{ext}"
        assert main(["mission", "convert", str(src), str(out)]) == 0
        assert load_mission(out).items == load_mission(src).items
