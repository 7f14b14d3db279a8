"""Campaign results on disk: one row per flight, written as the flights finish.

``OUT/lock`` holds the pid of the campaign writing there (a second one is refused).
``OUT/rows.jsonl`` is the journal (one JSON object a line, appended and flushed per row, exact
floats), from which ``--resume`` continues; ``OUT/rows.csv`` is appended with it, and
``OUT/rows.parquet`` rewritten (atomically) every few seconds and at the end, so an
interrupted campaign keeps every finished row in all three. ``OUT/campaign.json`` records the
campaign file's hash and the columns; a resume with another file is refused.
"""

from __future__ import annotations

import csv
import json
import math
import os
from collections.abc import Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any

ID_COLUMNS = ("row", "part", "sample", "controller", "seed")
METRIC_COLUMNS = (
    "status", "crash_reason", "crashed", "sim_s", "wall_s", "real_time_factor", "metrics_after_s",
    "rms_pos_err_m", "max_pos_err_m", "final_pos_err_m",
    "rms_transverse_err_m", "max_transverse_err_m", "final_transverse_err_m",
    "rms_speed_err_m_s", "rms_yaw_err_rad", "stack_status", "final_pos_ned_m", "extra_metrics",
)
TAIL_COLUMNS = ("scenario_yaml",)
# Columns that differ between two runs of the same row (wall-clock figures).
UNREPEATABLE = ("wall_s", "real_time_factor")


class ResultsError(ValueError):
    pass


def columns_for(value_columns: Iterable[str]) -> list[str]:
    return [*ID_COLUMNS, *value_columns, *METRIC_COLUMNS, *TAIL_COLUMNS]


def _csv_cell(v: Any) -> str:
    if v is None:
        return ""
    if isinstance(v, bool):
        return "true" if v else "false"
    if isinstance(v, float):
        return repr(v)
    return str(v)


class ResultsWriter:
    """Appends rows to the journal and the CSV; rewrites the Parquet file on ``checkpoint``."""

    def __init__(self, out_dir: Path, columns: Sequence[str], meta: Mapping[str, Any], *,
                 resume: bool) -> None:
        self.out_dir = out_dir
        self.columns = list(columns)
        self.rows: list[dict] = []
        out_dir.mkdir(parents=True, exist_ok=True)
        self._lock = take_lock(out_dir)
        self.journal_path = out_dir / "rows.jsonl"
        self.csv_path = out_dir / "rows.csv"
        self.parquet_path = out_dir / "rows.parquet"
        meta_path = out_dir / "campaign.json"
        if resume and meta_path.exists():
            old = json.loads(meta_path.read_text())
            if old.get("campaign_sha256") != meta["campaign_sha256"] or old.get("n_rows") != meta["n_rows"] \
                    or old.get("only_parts") != meta.get("only_parts"):
                raise ResultsError(f"{out_dir}: these results are of another campaign file, sample count or --part "
                                   "(the file changed since); use a new --out or --overwrite")
            self.rows = read_journal(self.journal_path, truncate=True)
        elif not resume and self.journal_path.exists() and self.journal_path.stat().st_size > 0:
            raise ResultsError(f"{out_dir} already holds results: --resume to continue them, "
                               "or --overwrite to start again")
        _atomic_write(meta_path, json.dumps({**meta, "columns": self.columns}, indent=1))
        self._journal = open(self.journal_path, "w" if not self.rows else "a", encoding="utf-8")
        # the CSV is rebuilt from the journal, so it always agrees with it
        self._csv_file = open(self.csv_path, "w", newline="", encoding="utf-8")
        self._csv = csv.writer(self._csv_file)
        self._csv.writerow(self.columns)
        for row in self.rows:
            self._csv.writerow([_csv_cell(row.get(c)) for c in self.columns])
        self._csv_file.flush()
        self.checkpoint()

    @property
    def done(self) -> set[int]:
        return {int(r["row"]) for r in self.rows}

    def add(self, row: Mapping[str, Any]) -> None:
        row = {c: row.get(c) for c in self.columns}
        self._journal.write(json.dumps(row) + "\n")
        self._journal.flush()
        self._csv.writerow([_csv_cell(row[c]) for c in self.columns])
        self._csv_file.flush()
        self.rows.append(row)

    def checkpoint(self) -> None:
        os.fsync(self._journal.fileno())
        write_parquet(self.parquet_path, self.rows, self.columns)

    def close(self) -> None:
        self.checkpoint()
        self._journal.close()
        self._csv_file.close()
        self._lock.unlink(missing_ok=True)


def check_unlocked(out_dir: Path) -> None:
    """Refuse a results directory that a live campaign process is writing."""
    lock = out_dir / "lock"
    try:
        pid = int(lock.read_text().strip() or 0)
    except (OSError, ValueError):
        return
    if pid and pid != os.getpid():
        try:
            os.kill(pid, 0)
        except ProcessLookupError:
            return  # a campaign that died: its lock is stale
        except PermissionError:
            pass
        raise ResultsError(f"{out_dir}: another campaign (pid {pid}) is writing these results")


def take_lock(out_dir: Path) -> Path:
    check_unlocked(out_dir)
    lock = out_dir / "lock"
    _atomic_write(lock, str(os.getpid()))
    return lock


def _atomic_write(path: Path, text: str) -> None:
    tmp = path.with_suffix(path.suffix + ".tmp")
    with open(tmp, "w", encoding="utf-8") as f:
        f.write(text)
        f.flush()
        os.fsync(f.fileno())
    os.replace(tmp, path)


def read_journal(path: Path, *, truncate: bool = False) -> list[dict]:
    """The rows of a journal; a last line cut short by a kill is dropped (and cut off)."""
    if not path.exists():
        return []
    data = path.read_bytes()
    end = data.rfind(b"\n") + 1
    if truncate and end != len(data):
        with open(path, "r+b") as f:
            f.truncate(end)
    rows = []
    for line in data[:end].splitlines():
        if line.strip():
            rows.append(json.loads(line))
    # a row flown twice (a resume racing a kill) counts once
    seen: dict[int, dict] = {}
    for r in rows:
        seen.setdefault(int(r["row"]), r)
    return list(seen.values())


def _arrow_column(values: list[Any]) -> Any:
    import pyarrow as pa

    present = [v for v in values if v is not None]
    if present and all(isinstance(v, bool) for v in present):
        return pa.array(values, type=pa.bool_())
    if present and all(isinstance(v, int) and not isinstance(v, bool) for v in present):
        return pa.array(values, type=pa.int64())
    if present and all(isinstance(v, (int, float)) and not isinstance(v, bool) for v in present):
        return pa.array([None if v is None else float(v) for v in values], type=pa.float64())
    return pa.array([None if v is None else (v if isinstance(v, str) else json.dumps(v)) for v in values],
                    type=pa.string())


def write_parquet(path: Path, rows: Sequence[Mapping[str, Any]], columns: Sequence[str]) -> None:
    import pyarrow as pa
    import pyarrow.parquet as pq

    ordered = sorted(rows, key=lambda r: int(r["row"]))
    table = pa.table({c: _arrow_column([r.get(c) for r in ordered]) for c in columns})
    tmp = path.with_suffix(".parquet.tmp")
    pq.write_table(table, tmp)
    os.replace(tmp, path)


def load_rows(results: str | Path) -> tuple[list[dict], Path]:
    """Rows of a results directory (or of its ``rows.jsonl`` / ``.parquet`` / ``.csv``), by row."""
    p = Path(results)
    out_dir = p if p.is_dir() else p.parent
    journal = out_dir / "rows.jsonl"
    if journal.exists():
        rows = read_journal(journal)
    elif p.suffix == ".parquet" or (out_dir / "rows.parquet").exists():
        import pyarrow.parquet as pq

        rows = pq.read_table(p if p.suffix == ".parquet" else out_dir / "rows.parquet").to_pylist()
    else:
        raise ResultsError(f"{results}: no campaign results here (rows.jsonl or rows.parquet)")
    return sorted(rows, key=lambda r: int(r["row"])), out_dir


def campaign_source(out_dir: Path) -> str:
    """The campaign file a results directory's scenarios resolve their relative names beside
    (``campaign.json``'s ``campaign``; else a ``campaign.yaml`` in the directory): what a
    re-flight of a row passes as its source."""
    meta_path = out_dir / "campaign.json"
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    return meta.get("campaign") or str(out_dir.resolve() / "campaign.yaml")


def same_metrics(a: Mapping[str, Any], b: Mapping[str, Any]) -> list[str]:
    """The metric columns on which two rows differ (NaN equals NaN), wall-clock ones aside."""
    bad = []
    for c in METRIC_COLUMNS:
        if c in UNREPEATABLE:
            continue
        x, y = a.get(c), b.get(c)
        if isinstance(x, float) and isinstance(y, float) and math.isnan(x) and math.isnan(y):
            continue
        if x != y:
            bad.append(c)
    return bad

