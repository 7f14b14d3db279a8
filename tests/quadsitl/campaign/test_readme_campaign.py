"""The README's campaign commands, run as written on ``mission/examples/campaigns/small.yaml``
with only sizes and paths swapped: its 15 s flights cut to 7 s (past the paths' 5 s settling,
so every row has its errors), one sample per part (``--n-samples 1``: 4 flights, rows 0-3),
results under a temporary ``campaigns/``. Each command runs through ``quadsitl.cli.main`` (the
console script's function) in this process; the campaign's flights run in its pool workers."""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import shutil
import signal
import socket
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import pytest

from quadsitl.campaign.results import UNREPEATABLE, load_rows
from quadsitl.cli import main
from quadsitl.log.readers import rrd_entities

ROOT = Path(__file__).resolve().parents[3]
SMALL = ROOT / "mission" / "examples" / "campaigns" / "small.yaml"
DURATION_S = 7.0
MAP = ("wind.steady_ned_m_s.horizontal_m_s", "reference.speed_m_s")
PARTS = {"trajectories": ("pid", "gpi"), "paths": ("pid", "tfl")}


def _repeatable(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in UNREPEATABLE} for r in rows]


@pytest.fixture(scope="module")
def small(tmp_path_factory) -> tuple[Path, str, str]:
    """(the campaigns/small results, the campaign's stdout, its stderr)."""
    tmp = tmp_path_factory.mktemp("readme-campaign")
    text = SMALL.read_text()
    assert text.count("duration_s: 15.0") == 2  # the base flight and the path generator's
    short = tmp / "small.yaml"
    short.write_text(text.replace("duration_s: 15.0", f"duration_s: {DURATION_S}"))
    out = tmp / "campaigns" / "small"
    so, se = io.StringIO(), io.StringIO()
    with contextlib.redirect_stdout(so), contextlib.redirect_stderr(se):
        # quadsitl campaign mission/examples/campaigns/small.yaml --out campaigns/small   # all cores
        code = main(["campaign", str(short), "--out", str(out), "--n-samples", "1"])
    assert code == 0, se.getvalue()
    return out, so.getvalue(), se.getvalue()


def test_small_campaign_writes_rows_summary_and_figures(small) -> None:
    out, stdout, stderr = small
    rows, _ = load_rows(out)
    assert [(r["row"], r["part"], r["controller"]) for r in sorted(rows, key=lambda r: r["row"])] == [
        (0, "trajectories", "pid"), (1, "trajectories", "gpi"), (2, "paths", "pid"), (3, "paths", "tfl")]
    for r in rows:
        assert r["status"] == "ok" and r["sim_s"] == pytest.approx(DURATION_S)
        assert 0 < r["rms_pos_err_m"] < 1.0  # flown: 0.006-0.03 m on these samples
        assert r["scenario_yaml"]  # the whole scenario: a row re-flies from the results alone
    assert (out / "rows.csv").read_text().count("\n") == 1 + 4
    assert "on pool ×" in stderr and "flew 4 flights (0 crashed, 0 errors)" in stderr
    summary = (out / "summary.md").read_text()
    for part, ctrls in PARTS.items():
        for c in ctrls:
            assert f"| {part} | {c} | 1 | 0% (0 crashed, 0 errors) |" in stdout
            assert f"| {part} | {c} | 1 |" in summary
        for fig in ("cdf", "paired", "map"):
            assert (out / f"{fig}_{part}.png").stat().st_size > 10_000


def test_replay_row_3_bit_for_bit_and_record_it(small, tmp_path: Path, capsys) -> None:
    out, _, _ = small
    rrd = tmp_path / "row3.rrd"
    # quadsitl campaign replay campaigns/small 3 --rrd row3.rrd
    assert main(["campaign", "replay", str(out), "3", "--rrd", str(rrd)]) == 0  # 1 if not bit for bit
    assert "replay is bit-for-bit the row's flight" in capsys.readouterr().err
    ents = rrd_entities(rrd)
    rows_50hz = round(DURATION_S * 50)
    assert ents["/world/vehicle"]["rows"] == rows_50hz and "sim_time" in ents["/world/vehicle"]["timelines"]
    assert ents["/world/reference/path"]["static_rows"] == 1  # row 3 is the TFL path flight


def test_replay_scenario_out_then_fly_it(small, tmp_path: Path, capsys) -> None:
    out, _, _ = small
    row3 = tmp_path / "row3.yaml"
    # quadsitl campaign replay campaigns/small 3 --scenario-out row3.yaml && quadsitl fly row3.yaml
    assert main(["campaign", "replay", str(out), "3", "--scenario-out", str(row3)]) == 0
    capsys.readouterr()
    assert main(["fly", str(row3), "--json"]) == 0  # --json: the table's figures, exactly
    flown = json.loads(capsys.readouterr().out)
    (row,) = (r for r in load_rows(out)[0] if r["row"] == 3)
    assert flown["controller"] == "tfl" and flown["seed"] == row["seed"]
    assert flown["rms_pos_err_m"] == row["rms_pos_err_m"]


def test_summary_with_a_map_rewrites_the_table_and_figures(small, capsys) -> None:
    out, _, _ = small
    for png in out.glob("*.png"):
        png.unlink()
    (out / "summary.md").unlink()
    # quadsitl campaign summary campaigns/small --map wind.steady_ned_m_s.horizontal_m_s reference.speed_m_s
    assert main(["campaign", "summary", str(out), "--map", *MAP]) == 0
    printed = capsys.readouterr().out
    for part, (ref, other) in PARTS.items():
        assert f"| {part} | {other} | 1 | 0% (0 crashed, 0 errors) |" in printed
        line = next(ln for ln in printed.splitlines() if ln.startswith(f"| {part} | {other} |"))
        assert re.search(rf"\| {ref} \| \d+% \| [\d.]+ \|$", line), line  # paired with the PID: win rate, ratio
        for fig in ("cdf", "paired", "map"):
            assert (out / f"{fig}_{part}.png").stat().st_size > 10_000
    assert "| trajectories | gpi | 1 |" in (out / "summary.md").read_text()


def _free_tcp_port() -> int:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


def _port_open(port: int) -> bool:
    with socket.socket(socket.AF_INET, socket.SOCK_STREAM) as s:
        return s.connect_ex(("127.0.0.1", port)) == 0


def _wait_for(path: Path, text: str, proc: subprocess.Popen, timeout_s: float) -> bool:
    end = time.monotonic() + timeout_s
    while time.monotonic() < end and proc.poll() is None:
        if text in path.read_text():
            return True
        time.sleep(0.2)
    return text in path.read_text()


def test_a_ray_cluster_flies_the_same_rows(small, tmp_path: Path, capsys) -> None:
    # ray start --head --port 6379 --num-cpus 2; quadsitl campaign ... --ray 127.0.0.1:6379; ray stop.
    # Swapped: a test port, the node on 127.0.0.1, no dashboard, and --block, so that the cluster is
    # this test's own process group and ends with it: `ray stop` stops every Ray process on the
    # machine (another test run's too), so the group is signalled instead.
    out_pool, _, _ = small
    ray_port = _free_tcp_port()  # the kernel's ephemeral range, outside Ray's worker ports (10002-19999)
    ray = Path(sys.executable).with_name("ray")
    assert ray.exists(), f"ray not installed beside {sys.executable} (the test extra installs it)"
    log = tmp_path / "ray.log"
    # its own Ray temp dir (short: Ray's Unix socket paths live there): `ray start` writes the
    # machine's "current cluster" file, which a plain ray.init() elsewhere would then join
    ray_tmp = Path(tempfile.mkdtemp(prefix="qsray-", dir="/tmp"))
    with open(log, "w") as f:
        head = subprocess.Popen([str(ray), "start", "--head", "--port", str(ray_port), "--num-cpus", "2",
                                 "--node-ip-address", "127.0.0.1", "--include-dashboard", "false", "--block"],
                                stdout=f, stderr=subprocess.STDOUT, start_new_session=True,
                                env={**os.environ, "RAY_TMPDIR": str(ray_tmp)})
    try:
        assert _wait_for(log, "Ray runtime started", head, 120), log.read_text()
        out = tmp_path / "campaigns" / "small-ray"
        short = next(out_pool.parent.parent.glob("small.yaml"))
        assert main(["campaign", str(short), "--out", str(out), "--ray", f"127.0.0.1:{ray_port}",
                     "--n-samples", "1", "--no-plots"]) == 0
        assert "on ray" in capsys.readouterr().err
    finally:
        # the group's GCS, raylet and workers end on SIGTERM at once; `ray start --block` itself
        # then waits up to 30 s (Ray's drain) before it leaves: it only waits, so it is killed
        os.killpg(head.pid, signal.SIGTERM)
        end = time.monotonic() + 20
        while time.monotonic() < end and _port_open(ray_port):
            time.sleep(0.2)
        os.killpg(head.pid, signal.SIGKILL)
        head.wait(10)
        written = (ray_tmp / "ray" / "ray_current_cluster").exists()
        shutil.rmtree(ray_tmp, ignore_errors=True)
    assert written  # the cluster file went to the test's temp dir, not the machine's /tmp/ray
    on_ray, pool = (sorted(load_rows(d)[0], key=lambda r: r["row"]) for d in (out, out_pool))
    assert json.dumps(_repeatable(on_ray)) == json.dumps(_repeatable(pool))  # the same rows, row order aside
    assert not _port_open(ray_port)  # the cluster's GCS is gone with it
