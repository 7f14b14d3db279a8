"""``quadsitl report FILE --out DIR``: PNG figures and a one-page summary of a flight.

FILE is a ``.npz`` series (``quadsitl fly --series``), a ``.rrd`` recording (``--rrd``), a
``.tlog`` (the daemon's telemetry log) or the ``.json`` ``quadsitl fly --json`` wrote (with
its series beside it). See ``quadsitl.log.figures`` for the figures.
"""

from __future__ import annotations

import argparse
import sys


def add_parser(subparsers: argparse._SubParsersAction) -> None:
    p = subparsers.add_parser(
        "report",
        help="figures and a metrics summary from a .npz series, .rrd, .tlog or fly .json",
        description=__doc__,
        formatter_class=argparse.RawDescriptionHelpFormatter,
    )
    p.add_argument("file", help="recording: .npz, .rrd, .tlog or .json")
    p.add_argument("--out", default="report", help="output directory (default: ./report)")
    p.add_argument(
        "--after", type=float, default=None, metavar="S",
        help="leave samples before S seconds out of the metrics (take-off transient); "
        "default: the scenario's metrics_after_s when the recording knows it, else 0",
    )
    p.set_defaults(func=run)


def run(args: argparse.Namespace) -> int:
    from quadsitl.log.figures import write_report
    from quadsitl.log.readers import RecordingError, load_any

    try:
        series = load_any(args.file)
    except RecordingError as exc:
        print(f"quadsitl report: {exc}", file=sys.stderr)
        return 2
    if len(series) == 0:
        print(f"quadsitl report: {args.file}: no samples", file=sys.stderr)
        return 2
    after_s = args.after
    if after_s is None:
        known = series.meta.get("metrics_after_s")
        after_s = float(known) if isinstance(known, (int, float)) else 0.0
    for path in write_report(series, args.out, after_s=after_s):
        print(path)
    return 0
