"""A real (short) flight of the TFL paper scenario recorded to .rrd and .npz, read back and
reported: the loggers against the actual runtime, simulator and TFL controller.

The flights are the README's commands, run through ``quadsitl.cli.main`` (the console
script's function) with only ``--duration 2`` added and the files in a temporary directory:
``quadsitl fly mission/examples/tfl-paper.yaml --rrd tfl.rrd --series tfl.npz --plot fig3.png``,
``quadsitl fly mission/examples/tfl-paper.yaml --json --plot fig3.png --rrd tfl.rrd``,
``quadsitl report tfl.npz --out report/``; and ``rerun tfl.rrd`` as the viewer binary's own
loader without its window (``rerun rrd verify tfl.rrd``).
"""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from quadsitl.cli import main
from quadsitl.log.figures import fig3_data
from quadsitl.log.readers import load_any, rrd_entities

ROOT = Path(__file__).resolve().parents[3]
SCENARIO = ROOT / "mission" / "examples" / "tfl-paper.yaml"
PERIOD_US = 20_000  # --log-hz 50, the default
DURATION_S = 2.0
PNG = b"\x89PNG\r\n\x1a\n"


@pytest.fixture(scope="module")
def recorded(tmp_path_factory) -> Path:
    """The Reports section's ``fly ... --rrd tfl.rrd --series tfl.npz --plot fig3.png``."""
    tmp = tmp_path_factory.mktemp("flight")
    assert main(["fly", str(SCENARIO), "--rrd", str(tmp / "tfl.rrd"), "--series", str(tmp / "tfl.npz"),
                 "--plot", str(tmp / "fig3.png"), "--duration", str(DURATION_S)]) == 0
    return tmp


@pytest.fixture(scope="module")
def flown_json(tmp_path_factory) -> tuple[Path, dict]:
    """The headless section's ``fly ... --json --plot fig3.png --rrd tfl.rrd``: (dir, metrics)."""
    import contextlib
    import io

    tmp = tmp_path_factory.mktemp("flight-json")
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        assert main(["fly", str(SCENARIO), "--json", "--plot", str(tmp / "fig3.png"), "--rrd", str(tmp / "tfl.rrd"),
                     "--duration", str(DURATION_S)]) == 0
    return tmp, json.loads(out.getvalue())


def test_rrd_of_a_real_flight_has_every_entity_at_the_logging_rate(recorded):
    ents = rrd_entities(recorded / "tfl.rrd")
    rows = round(DURATION_S * 1e6) // PERIOD_US
    for e in ("/world/vehicle", "/world/vehicle/thrust", "/plots/position/north", "/plots/thrust/rotors",
              "/plots/signals/eta12_speed_m_s", "/plots/signals/xi_transverse_1_m"):
        # TFL publishes its signals from its first step on (the observer at t = 0 may precede it)
        assert ents[e]["rows"] in (rows, rows - 1), e
    assert ents["/world/vehicle"]["rows"] == rows
    assert ents["/world/reference/path"]["static_rows"] == 1
    assert ents["/world/vehicle/airframe/rotors"]["static_rows"] == 1


def test_rrd_and_npz_of_the_same_flight_agree(recorded, flown_json):
    _, metrics = flown_json  # the same scenario, seed and duration: the same flight, bit for bit
    a, b = load_any(recorded / "tfl.rrd"), load_any(recorded / "tfl.npz")
    assert len(a) == len(b) == round(DURATION_S * 1e6) // PERIOD_US
    np.testing.assert_allclose(a.pos_ned_m, b.pos_ned_m, atol=1e-12)
    np.testing.assert_allclose(a.rotor_thrust_n, b.rotor_thrust_n, atol=1e-12)
    np.testing.assert_allclose(a.signals["eta12_speed_m_s"], b.signals["eta12_speed_m_s"], equal_nan=True)
    assert a.meta["scenario"] == b.meta["scenario"] == "tfl-paper"
    assert a.meta["rms_transverse_err_m"] == pytest.approx(metrics["rms_transverse_err_m"])


def test_report_of_the_tfl_flight_draws_fig3_from_tfl_signals(recorded, capsys):
    s = load_any(recorded / "tfl.npz")
    got = fig3_data(s)
    assert got is not None and got[4] is True  # η₁₂, η₂₁ from TFL itself, not reconstructed
    capsys.readouterr()
    # 2 s recorded, before the scenario's metrics_after_s (15 s): the summary's figures read nan
    # (the rotor-thrust row once failed the whole report on the empty window)
    assert main(["report", str(recorded / "tfl.npz"), "--out", str(recorded / "report")]) == 0
    printed = {Path(line).name for line in capsys.readouterr().out.splitlines()}
    names = {p.name for p in (recorded / "report").iterdir()}
    assert {"path3d.png", "position_errors.png", "tfl_fig3.png", "thrust.png", "attitude.png",
            "summary.md", "summary.png"} <= names == printed


def test_fly_plot_writes_fig3_and_json_rrd_beside_it(recorded, flown_json):
    tmp, metrics = flown_json
    for d in (recorded, tmp):
        data = (d / "fig3.png").read_bytes()
        assert data.startswith(PNG) and len(data) > 20_000
    assert metrics["controller"] == "tfl" and metrics["sim_s"] == pytest.approx(DURATION_S) and not metrics["crashed"]
    for key in ("rms_transverse_err_m", "max_transverse_err_m", "rms_speed_err_m_s", "rms_yaw_err_rad"):
        assert key in metrics  # a path scenario's metrics
    assert rrd_entities(tmp / "tfl.rrd")["/world/vehicle"]["rows"] == round(DURATION_S * 1e6) // PERIOD_US


def test_the_rerun_viewer_loads_the_recording(recorded):
    # `rerun tfl.rrd` opens a window; its `rrd verify` loads and checks the same file headless
    rerun = Path(sys.executable).with_name("rerun")
    assert rerun.exists(), f"rerun not installed beside {sys.executable} (rerun-sdk installs it)"
    out = subprocess.run([str(rerun), "rrd", "verify", str(recorded / "tfl.rrd")], capture_output=True, text=True,
                         timeout=60, check=False)
    assert out.returncode == 0 and "verified without error" in out.stdout + out.stderr, out.stdout + out.stderr
