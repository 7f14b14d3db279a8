"""``quadsitl campaign``: many ``quadsitl fly`` flights over an envelope, and their rows.

    quadsitl campaign FILE [--out DIR] [--workers N | --ray [ADDRESS]] [--resume | --overwrite]
    quadsitl campaign replay RESULTS ROW [--rrd FILE] [--scenario-out FILE] [--json]
    quadsitl campaign summary RESULTS [--map X Y]

The file format is documented in ``quadsitl/campaign/spec.py``. Results go to ``--out``
(default ``campaigns/<name>``): ``rows.parquet``, ``rows.csv``, ``rows.jsonl`` (the journal
``--resume`` reads), ``summary.md`` / ``summary.json`` and the figures. A progress bar is
drawn on stderr when it is a terminal. Exit status: 0 done, 1 replay differs from its row,
2 bad file or options (before any flight), 130 interrupted (finished rows kept).
"""

from __future__ import annotations

import argparse
import json
import sys
from pathlib import Path
from typing import Any

ACTIONS = ("replay", "summary")


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser(
        "campaign", help="fly a campaign file: many scenarios × controllers, rows, summary, plots",
        description="Fly a campaign (FILE), re-fly one row (replay RESULTS ROW), or summarise "
                    "results (summary RESULTS). The format is documented in quadsitl/campaign/spec.py.",
        usage="quadsitl campaign FILE [options] | replay RESULTS ROW [options] | summary RESULTS [options]",
    )
    p.add_argument("args", nargs=argparse.REMAINDER, help="FILE [options], or replay / summary ... "
                   "(see `quadsitl campaign FILE --help`, `quadsitl campaign replay --help`)")
    p.set_defaults(func=run)


def _run_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="quadsitl campaign", description="Fly a campaign file.")
    p.add_argument("file", help="campaign YAML (see mission/examples/campaigns/)")
    p.add_argument("--out", metavar="DIR", help="results directory (default campaigns/<name>)")
    p.add_argument("--workers", type=int, metavar="N", help="local worker processes (default: one per core)")
    p.add_argument("--ray", nargs="?", const="local", metavar="ADDRESS",
                   help="run on Ray: a local Ray, or the cluster at ADDRESS (e.g. 127.0.0.1:6379 or auto)")
    p.add_argument("--resume", action="store_true", help="continue the results in --out")
    p.add_argument("--overwrite", action="store_true", help="discard the results in --out")
    p.add_argument("--n-samples", type=int, metavar="N", help="override every part's n_samples")
    p.add_argument("--part", action="append", metavar="NAME",
                   help="fly only this part (repeatable); its samples are those of the whole campaign")
    p.add_argument("--map", nargs=2, metavar=("X", "Y"), help="columns of the crash/error map")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    p.add_argument("--progress", action=argparse.BooleanOptionalAction, default=None,
                   help="draw the progress bar (default: when stderr is a terminal)")
    return p


def _replay_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="quadsitl campaign replay",
                                description="Re-fly one row of a campaign and check it bit for bit.")
    p.add_argument("results", help="results directory (or its rows.parquet / rows.jsonl)")
    p.add_argument("row", type=int, help="the row number (column `row`)")
    p.add_argument("--rrd", metavar="FILE", help="record the flight to a rerun .rrd file")
    p.add_argument("--scenario-out", metavar="FILE", help="write the row's scenario (for `quadsitl fly`)")
    p.add_argument("--log-hz", type=float, default=50.0, help="recording rate (default 50 Hz)")
    p.add_argument("--json", action="store_true", help="print the re-flown metrics as JSON")
    return p


def _summary_parser() -> argparse.ArgumentParser:
    p = argparse.ArgumentParser(prog="quadsitl campaign summary",
                                description="Summary table and figures of campaign results.")
    p.add_argument("results", help="results directory")
    p.add_argument("--part", action="append", metavar="NAME",
                   help="fly only this part (repeatable); its samples are those of the whole campaign")
    p.add_argument("--map", nargs=2, metavar=("X", "Y"), help="columns of the crash/error map")
    p.add_argument("--no-plots", action="store_true", help="skip the figures")
    return p


def run(args: argparse.Namespace) -> int:
    argv = list(args.args)
    if not argv or argv[0] in ("-h", "--help"):
        _run_parser().print_help()
        print("\nalso: quadsitl campaign replay RESULTS ROW [--rrd FILE]; quadsitl campaign summary RESULTS")
        return 0 if argv else 2
    if argv[0] == "replay":
        return _replay(_replay_parser().parse_args(argv[1:]))
    if argv[0] == "summary":
        return _summary(_summary_parser().parse_args(argv[1:]))
    return _campaign(_run_parser().parse_args(argv))


def _err(msg: Any) -> int:
    print(f"quadsitl campaign: {msg}", file=sys.stderr)
    return 2


def _campaign(a: argparse.Namespace) -> int:
    import shutil

    from quadsitl.campaign.results import ResultsError, ResultsWriter, check_unlocked, columns_for
    from quadsitl.campaign.runner import Backend, default_workers, run_flights
    from quadsitl.campaign.sampler import flights
    from quadsitl.campaign.spec import CampaignError, load_campaign

    if a.resume and a.overwrite:
        return _err("--resume and --overwrite exclude each other")
    if a.workers is not None and a.workers < 1:
        return _err("--workers must be ≥ 1")
    if a.n_samples is not None and a.n_samples < 1:
        return _err("--n-samples must be ≥ 1")
    try:
        camp = load_campaign(a.file, n_samples=a.n_samples, parts=a.part)
        tasks = flights(camp)
    except (CampaignError, OSError) as exc:
        return _err(exc)
    out = Path(a.out) if a.out else Path("campaigns") / camp.name
    value_cols = list(dict.fromkeys(k for t in tasks for k in t.values))
    meta = {"campaign": str(camp.source), "campaign_sha256": camp.text_sha256, "sampler_seed": camp.sampler_seed,
            "n_rows": len(tasks), "only_parts": a.part, "parts": {p.name: list(p.controllers) for p in camp.parts},
            "map": list(a.map or camp.map_axes or []) or None}
    try:
        if a.overwrite and out.exists():
            check_unlocked(out)
            shutil.rmtree(out)
        writer = ResultsWriter(out, columns_for(value_cols), meta, resume=a.resume)
    except ResultsError as exc:
        return _err(exc)
    if a.ray is not None and a.ray != "local":  # a cluster: all its CPUs unless told
        backend = Backend("ray", workers=a.workers, address=a.ray)
    else:
        workers = a.workers or default_workers()
        kind = "ray" if a.ray else ("serial" if workers == 1 else "pool")
        backend = Backend(kind, workers=workers)
    todo = len(tasks) - len(writer.done)
    where = backend.kind if backend.kind == "serial" else f"{backend.kind} ×{backend.workers or 'all CPUs'}"
    print(f"campaign {camp.name}: {len(tasks)} flights ({todo} to fly) on {where} → {out}", file=sys.stderr)
    try:
        report = run_flights(tasks, writer, backend, progress=a.progress)
    finally:
        writer.close()
    rate = report.sim_s / report.wall_s if report.wall_s > 0 else 0.0
    print(f"flew {report.flown} flights ({report.crashed} crashed, {report.errors} errors) in "
          f"{report.wall_s:.1f} s: {rate:.1f} simulated vehicle-seconds per second", file=sys.stderr)
    _write_summary(writer.rows, out, meta, plots=not a.no_plots)
    if report.interrupted:
        print(f"interrupted: {len(writer.rows)}/{len(tasks)} rows kept; continue with --resume", file=sys.stderr)
        return 130
    return 0


def _write_summary(rows: list[dict], out: Path, meta: dict, *, plots: bool, map_axes: list | None = None) -> None:
    from quadsitl.campaign.summary import summarise, summary_markdown

    parts = meta["parts"]
    entries = summarise(rows, parts)
    text = summary_markdown(entries)
    (out / "summary.md").write_text(text)
    (out / "summary.json").write_text(json.dumps(entries, indent=1))
    print(text)
    if plots and rows:
        from quadsitl.campaign.plots import numeric_columns, plot_part
        from quadsitl.campaign.results import METRIC_COLUMNS, TAIL_COLUMNS

        axes = map_axes or meta.get("map")
        if not axes:
            cols = [c for c in meta.get("columns", []) if c not in ("row", "sample", "seed")]
            num = numeric_columns(rows, [c for c in cols if c not in (*METRIC_COLUMNS, *TAIL_COLUMNS)])
            axes = num[:2] if len(num) >= 2 else None
        written = []
        for part, ctrls in parts.items():
            written += plot_part(rows, part, ctrls, out, tuple(axes) if axes else None)
        print("figures: " + ", ".join(str(w) for w in written), file=sys.stderr)


def _load(results: str) -> tuple[list[dict], Path, dict]:
    from quadsitl.campaign.results import load_rows

    rows, out = load_rows(results)
    meta_path = out / "campaign.json"
    meta = json.loads(meta_path.read_text()) if meta_path.exists() else {}
    return rows, out, meta


def _summary(a: argparse.Namespace) -> int:
    from quadsitl.campaign.results import ResultsError

    try:
        rows, out, meta = _load(a.results)
    except (ResultsError, OSError) as exc:
        return _err(exc)
    if "parts" not in meta:
        meta["parts"] = {}
        for r in rows:
            meta["parts"].setdefault(r["part"], [])
            if r["controller"] not in meta["parts"][r["part"]]:
                meta["parts"][r["part"]].append(r["controller"])
    _write_summary(rows, out, meta, plots=not a.no_plots, map_axes=a.map)
    return 0


def _replay(a: argparse.Namespace) -> int:
    import yaml

    from quadsitl.campaign.results import ResultsError, campaign_source, same_metrics
    from quadsitl.campaign.runner import fly_scenario
    from quadsitl.cli.fly import attach_recorders
    from quadsitl.runtime.scheduler import period_us_from_hz

    try:
        rows, out, _ = _load(a.results)
    except (ResultsError, OSError) as exc:
        return _err(exc)
    row = next((r for r in rows if int(r["row"]) == a.row), None)
    if row is None:
        return _err(f"{a.results}: no row {a.row} (rows {rows[0]['row']}…{rows[-1]['row']})" if rows
                    else f"{a.results}: no rows")
    scenario = yaml.safe_load(row["scenario_yaml"])
    if a.scenario_out:
        Path(a.scenario_out).write_text(yaml.safe_dump(scenario, sort_keys=False))
    source = campaign_source(out)
    finish = None

    def attach(flight: Any) -> None:
        nonlocal finish
        finish = attach_recorders(flight.scenario, flight, rrd=a.rrd, series_path=None, plot=None,
                                  log_period_us=period_us_from_hz(a.log_hz))

    again = fly_scenario(scenario, source, attach=attach if a.rrd else None)
    if finish is not None:
        finish(again)
    diff = same_metrics(row, again)
    if a.json:
        print(json.dumps(again, sort_keys=True))
    print(f"row {a.row}: part {row['part']}, sample {row['sample']}, controller {row['controller']}, "
          f"seed {row['seed']}: {again['status']}"
          + (f" ({again['crash_reason']})" if again.get("crash_reason") else ""), file=sys.stderr)
    for k in ("rms_pos_err_m", "max_pos_err_m", "rms_transverse_err_m"):
        if again.get(k) is not None:
            print(f"  {k:22s} {again[k]:.6f}   (row: {row.get(k)})", file=sys.stderr)
    if diff:
        print(f"replay differs from the row in: {', '.join(diff)}", file=sys.stderr)
        return 1
    print("replay is bit-for-bit the row's flight", file=sys.stderr)
    return 0


