"""The runner: the same rows on one worker, a process pool and a real local Ray; replay
re-flies a row bit for bit; an interrupted campaign resumes without repeating or losing a row."""

from __future__ import annotations

import json
import os
import shutil
import signal
import subprocess
import sys
import time
from pathlib import Path

import pytest

from quadsitl.campaign.results import UNREPEATABLE, ResultsWriter, columns_for, load_rows, read_journal
from quadsitl.campaign.runner import Backend, ray_rows, run_flights, task_payload
from quadsitl.campaign.sampler import flights
from quadsitl.campaign.spec import load_campaign
from quadsitl.cli import main


def _run(campaign: Path, out: Path, backend: Backend) -> list[dict]:
    tasks = flights(load_campaign(campaign))
    cols = columns_for(dict.fromkeys(k for t in tasks for k in t.values))
    writer = ResultsWriter(out, cols, {"campaign_sha256": "x", "n_rows": len(tasks)}, resume=False)
    report = run_flights(tasks, writer, backend, progress=False)
    writer.close()
    assert report.flown == len(tasks) and not report.interrupted
    return sorted(writer.rows, key=lambda r: r["row"])


def _repeatable(rows: list[dict]) -> list[dict]:
    return [{k: v for k, v in r.items() if k not in UNREPEATABLE} for r in rows]


@pytest.fixture(scope="module")
def local_ray():
    import ray  # the test extra installs it: a missing backend fails

    ray.init(num_cpus=2, include_dashboard=False, log_to_driver=False)
    yield ray
    ray.shutdown()


def test_rows_are_identical_on_one_worker_two_workers_and_ray(tiny_campaign: Path, tmp_path: Path,
                                                             local_ray) -> None:
    serial = _run(tiny_campaign, tmp_path / "serial", Backend("serial"))
    pool = _run(tiny_campaign, tmp_path / "pool", Backend("pool", workers=2))
    on_ray = _run(tiny_campaign, tmp_path / "ray", Backend("ray", workers=2))
    assert [r["row"] for r in serial] == list(range(6))
    assert all(r["status"] in ("ok", "crashed") for r in serial)
    assert _repeatable(pool) == _repeatable(serial)
    assert _repeatable(on_ray) == _repeatable(serial)
    # the three writers agree on disk too (Parquet and CSV beside the journal)
    import pyarrow.parquet as pq

    table = pq.read_table(tmp_path / "ray" / "rows.parquet").to_pylist()
    assert _repeatable(table) == _repeatable(on_ray)
    csv_lines = (tmp_path / "pool" / "rows.csv").read_text().splitlines()
    assert len(csv_lines) == 1 + 6


def test_a_ray_task_whose_worker_dies_is_retried(tiny_campaign: Path, tmp_path: Path, local_ray) -> None:
    from quadsitl.campaign.runner import fly_task

    marker = tmp_path / "died-once"

    def dies_once(task: dict) -> dict:  # a closure: Ray ships it by value
        if not marker.exists():
            marker.write_text("x")
            os._exit(1)  # the worker process is lost mid-flight
        return fly_task(task)

    task = task_payload(flights(load_campaign(tiny_campaign))[0])
    rows = list(ray_rows([task], Backend("ray", workers=2), fn=dies_once))
    assert marker.exists() and len(rows) == 1 and rows[0]["row"] == 0


@pytest.fixture(scope="module")
def flown_serially(tmp_path_factory) -> Path:
    """The tiny campaign flown once through the CLI on one worker (the replay tests read it)."""
    from .conftest import TINY

    tmp = tmp_path_factory.mktemp("flown")
    (tmp / "tiny.yaml").write_text(TINY)
    out = tmp / "out"
    assert main(["campaign", str(tmp / "tiny.yaml"), "--out", str(out), "--workers", "1", "--no-plots"]) == 0
    return out


def test_replay_reflies_a_row_bit_for_bit(flown_serially: Path, tmp_path: Path, capsys) -> None:
    out = flown_serially
    rows, _ = load_rows(out)
    assert len(rows) == 6
    capsys.readouterr()
    for row in (1, 4):  # a GPI trajectory row, a PID path row
        assert main(["campaign", "replay", str(out), str(row), "--json",
                     "--scenario-out", str(tmp_path / "s.yaml")]) == 0
        again = json.loads(capsys.readouterr().out)
        for k in ("rms_pos_err_m", "max_pos_err_m", "final_pos_err_m", "sim_s", "status"):
            assert again[k] == rows[row][k]
    # the written scenario is a plain `quadsitl fly` file that flies the same flight
    out_fly = subprocess.run([sys.executable, "-m", "quadsitl.cli", "fly", str(tmp_path / "s.yaml"), "--json"],
                             capture_output=True, text=True, timeout=120, check=False)
    assert json.loads(out_fly.stdout)["rms_pos_err_m"] == rows[4]["rms_pos_err_m"]
    # the summary and the figures were written
    assert "| traj | gpi |" in (out / "summary.md").read_text()


def test_replay_notices_a_row_that_does_not_match(flown_serially: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    shutil.copytree(flown_serially, out)  # a copy: the other replay test reads the original
    lines = (out / "rows.jsonl").read_text().splitlines()
    row = json.loads(lines[0])
    row["rms_pos_err_m"] += 1e-12
    lines[0] = json.dumps(row)
    (out / "rows.jsonl").write_text("\n".join(lines) + "\n")
    assert main(["campaign", "replay", str(out), "0"]) == 1


# flights long enough (12 s simulated, about 1 s of wall time each) that the rows after the
# first two cannot all finish before the Ctrl-C lands: 2 s flights took 0.17 s each, and a
# campaign once finished between two polls of its journal
SLOW = ("  duration_s: 2.0\ndimensions:", "  duration_s: 12.0\ndimensions:")


def _slow(text: str) -> str:
    assert SLOW[0] in text
    return text.replace(*SLOW)


def _sigint_default() -> None:
    # as a terminal's foreground job has it: a shell starts background jobs (CI scripts run
    # under `cmd &`, nohup) with SIGINT ignored, and an ignored signal stays ignored across exec
    signal.signal(signal.SIGINT, signal.SIG_DFL)


def _interrupt_after_two_rows(campaign: Path, out: Path, backend: list[str]) -> str:
    """Start `quadsitl campaign` in its own process group and Ctrl-C the group (as a terminal
    does) once two rows are on disk; it must stop with exit 130. Returns its stderr."""
    proc = subprocess.Popen([sys.executable, "-m", "quadsitl.cli", "campaign", str(campaign), "--out", str(out),
                             "--no-plots", *backend], stdout=subprocess.PIPE, stderr=subprocess.PIPE, text=True,
                            start_new_session=True, preexec_fn=_sigint_default)  # noqa: PLW1509 - only signal() runs there
    journal = out / "rows.jsonl"
    deadline = time.monotonic() + 180
    while time.monotonic() < deadline and proc.poll() is None:
        if journal.exists() and journal.read_text().count("\n") >= 2:
            break
        time.sleep(0.05)
    os.killpg(proc.pid, signal.SIGINT)
    _, err = proc.communicate(timeout=120)
    assert proc.returncode == 130, err
    return err


def test_an_interrupted_campaign_resumes_without_repeating_or_losing_a_row(tiny_campaign: Path,
                                                                          tmp_path: Path) -> None:
    out = tmp_path / "out"
    journal = out / "rows.jsonl"
    tiny_campaign.write_text(_slow(tiny_campaign.read_text()))
    err = _interrupt_after_two_rows(tiny_campaign, out, ["--workers", "1"])
    assert "interrupted" in err
    kept = read_journal(journal)
    assert 2 <= len(kept) < 6
    # a kill in the middle of a write leaves half a line: it is dropped, not misread
    with open(journal, "a") as f:
        f.write('{"row": 5, "part": "pa')
    assert main(["campaign", str(tiny_campaign), "--out", str(out), "--workers", "1", "--no-plots"]) == 2
    assert main(["campaign", str(tiny_campaign), "--out", str(out), "--workers", "2", "--no-plots",
                 "--resume"]) == 0
    rows, _ = load_rows(out)
    ids = [int(r["row"]) for r in (json.loads(line) for line in journal.read_text().splitlines())]
    assert sorted(ids) == list(range(6))  # each row once
    fresh = _run(tiny_campaign, tmp_path / "fresh", Backend("serial"))
    assert _repeatable(rows) == _repeatable(fresh)
    assert len((out / "rows.csv").read_text().splitlines()) == 1 + 6
    # the campaign file changed: its results are not continued
    tiny_campaign.write_text(tiny_campaign.read_text().replace("sampler_seed: 3", "sampler_seed: 9"))
    assert main(["campaign", str(tiny_campaign), "--out", str(out), "--resume", "--no-plots"]) == 2


def test_a_second_campaign_on_the_same_results_is_refused(tiny_campaign: Path, tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "lock").write_text(str(os.getppid()))  # a live process holds it
    for extra in ([], ["--resume"], ["--overwrite"]):
        assert main(["campaign", str(tiny_campaign), "--out", str(out), "--no-plots", *extra]) == 2
    (out / "lock").write_text("999999999")  # a dead one: stale, taken over
    assert main(["campaign", str(tiny_campaign), "--out", str(out), "--no-plots", "--workers", "1",
                 "--n-samples", "1"]) == 0
    assert not (out / "lock").exists()


@pytest.mark.parametrize("backend", [["--workers", "2"], ["--ray"]], ids=["pool", "ray"])
def test_ctrl_c_stops_a_pool_or_ray_campaign_keeping_its_rows(tmp_path: Path, backend: list[str]) -> None:
    from .conftest import TINY

    campaign = tmp_path / "c.yaml"
    campaign.write_text(_slow(TINY.replace("n_samples: 2", "n_samples: 6")))  # 14 flights
    out = tmp_path / "out"
    journal = out / "rows.jsonl"
    err = _interrupt_after_two_rows(campaign, out, backend)
    kept = read_journal(journal)
    assert 2 <= len(kept) < 14 and len({r["row"] for r in kept}) == len(kept)
    assert f"interrupted: {len(kept)}/14 rows kept" in err
