"""``quadsitl fly SCENARIO.yaml``: one headless flight in lockstep, scored on the true state.

Prints one JSON object with ``--json`` (metrics, see ``quadsitl.runtime.flight.fly``), else
a short human summary. ``--rrd``, ``--series`` and ``--plot`` record the flight through the
observers of ``quadsitl.log`` at ``--log-hz``; a progress bar appears on a terminal only.
Exit status: 0 flown, 1 crashed, 2 bad scenario or options.
"""

from __future__ import annotations

import argparse
import json
import math
import sys
from collections.abc import Callable
from typing import Any


def add_parser(sub: argparse._SubParsersAction) -> None:
    p = sub.add_parser("fly", help="fly a scenario file headless, in lockstep, and score it")
    p.add_argument("scenario", help="scenario YAML file (see mission/examples/)")
    p.add_argument("--json", action="store_true", help="print the metrics as one JSON object")
    p.add_argument("--controller", help="fly this controller instead (pid, gpi, tfl; paper: gpi for a trajectory, tfl for a path)")
    p.add_argument("--seed", type=int, help="override the scenario's seed")
    p.add_argument("--duration", type=float, metavar="S", help="override the duration (s)")
    p.add_argument("--rrd", metavar="FILE", help="record the flight to a rerun .rrd file")
    p.add_argument("--series", metavar="FILE", help="save time series (.npz) for `quadsitl report`")
    p.add_argument("--plot", metavar="PNG", help="write the along-path speed/yaw figure (TFL Fig. 3)")
    p.add_argument("--log-hz", type=float, default=50.0, help="recording rate (default 50 Hz)")
    p.set_defaults(func=run)


def _finite_or_none(value: Any) -> Any:
    if isinstance(value, float) and not math.isfinite(value):
        return None
    return value


def run(args: argparse.Namespace) -> int:
    import dataclasses

    from qsconfig import SchemaError
    from quadsitl.control.registry import UnknownControllerName
    from quadsitl.runtime.flight import build_flight, fly
    from quadsitl.runtime.scheduler import period_us_from_hz
    from quadsitl.scenario import load_scenario

    try:
        scenario = load_scenario(args.scenario)
        if args.duration is not None:
            if not args.duration > 0:
                raise SchemaError("--duration", "must be > 0")
            scenario = dataclasses.replace(scenario, duration_s=args.duration)
        flight = build_flight(scenario, controller=args.controller, seed=args.seed)
        log_period_us = period_us_from_hz(args.log_hz)
    except (SchemaError, UnknownControllerName, ValueError) as exc:
        print(f"quadsitl fly: {exc}", file=sys.stderr)
        return 2

    finish = attach_recorders(scenario, flight, rrd=args.rrd, series_path=args.series,
                              plot=args.plot, log_period_us=log_period_us)
    from quadsitl.log.progress import progress_bar

    # simulated seconds: the bar's rate is the real-time factor
    bar = progress_bar(scenario.duration_s, unit=" sim s", desc="fly",
                       bar_format="{desc} {percentage:3.0f}%|{bar}| {n:.1f}/{total:.1f} s "
                                  "[{elapsed}<{remaining}, {rate_fmt}]")
    metrics = fly(flight, progress=lambda frac: bar.update(frac * scenario.duration_s - bar.n))
    bar.close()

    clean = {k: _finite_or_none(v) for k, v in metrics.items()}
    finish(clean)

    if args.json:
        print(json.dumps(clean, sort_keys=True))
    else:
        _print_summary(clean)
    return 1 if metrics["crashed"] else 0


def attach_recorders(scenario: Any, flight: Any, *, rrd: str | None, series_path: str | None,
                     plot: str | None, log_period_us: int) -> Callable[[dict[str, Any]], None]:
    """Attach the ``--rrd`` / ``--series`` / ``--plot`` recorders to a built flight; the
    returned function writes them once the flight is over (given its metrics)."""
    rerun_logger = series = None
    if rrd:
        from quadsitl.log.rerun_log import RerunLogger, airframe_from, open_recording

        rec = open_recording(rrd_path=rrd)
        rerun_logger = RerunLogger(
            rec, airframe=airframe_from(scenario.vehicle), reference_horizon_s=scenario.duration_s
        )
        rerun_logger.attach(flight.es, log_period_us)
    if series_path or plot:
        from quadsitl.log.series import SeriesRecorder

        series = SeriesRecorder(reference_horizon_s=scenario.duration_s)
        series.attach(flight.es, log_period_us)

    def finish(clean: dict[str, Any]) -> None:
        if rerun_logger is not None:
            rerun_logger.close(meta=clean)  # the scenario and its metrics travel with the recording
        if series is not None:
            s = series.to_series(clean)
            if series_path:
                from quadsitl.log.series import save_series

                save_series(s, series_path)
            if plot:
                from quadsitl.log.figures import plot_fig3

                if plot_fig3(s, plot) is None:
                    print("quadsitl: --plot needs a path-following (TFL) flight", file=sys.stderr)

    return finish


def _print_summary(m: dict[str, Any]) -> None:
    print(f"{m['scenario']}: controller {m['controller']}, seed {m['seed']}, "
          f"{m['sim_s']:.1f} s simulated in {m['wall_s']:.2f} s ({m['real_time_factor']:.0f}× real time)")
    for key in ("rms_pos_err_m", "max_pos_err_m", "final_pos_err_m", "rms_transverse_err_m",
                "max_transverse_err_m", "rms_speed_err_m_s", "rms_yaw_err_rad"):
        if m.get(key) is not None:
            print(f"  {key:22s} {m[key]:.4f}")
    print(f"  crashed                {m['crashed']}" + (f" ({m['crash_reason']})" if m["crashed"] else ""))
