"""Command-line entry point: ``quadsitl <command> ...`` (also ``python -m quadsitl``).

The composition root. Each command lives in its own module of this package, which provides
``add_parser(subparsers)`` and ``run(args) -> int`` and imports its heavy dependencies
inside ``run`` so that ``quadsitl --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import os

# BLAS on one thread in every quadsitl process (the daemon, flights, campaign workers and Ray
# workers inherit it), unless the caller chose otherwise. Our matrices are tiny (4×4 to
# 12×12: GPI's design and governor, the estimator) and the parallelism is one process per
# core; OpenBLAS's threads add only their hand-offs, which on a busy 2-core machine made
# scipy's expm of a 6×6 matrix 15.7 ms instead of 0.025 ms (GPI's set-up computes 24 of
# them). Set before anything imports numpy: the commands import it inside ``run``.
BLAS_THREAD_VARS = ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS")


def one_blas_thread() -> None:
    for var in BLAS_THREAD_VARS:
        os.environ.setdefault(var, "1")


one_blas_thread()

# command name → module implementing it
COMMANDS: dict[str, str] = {
    "up": "quadsitl.cli.up",
    "fly": "quadsitl.cli.fly",
    "mission": "quadsitl.cli.mission",
    "report": "quadsitl.cli.report",
    "campaign": "quadsitl.cli.campaign",
    "key": "quadsitl.cli.key",
}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="quadsitl",
        description="MAVLink SITL quadrotor flight stack (GPI, TFL and cascaded-PID control).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    for module_name in COMMANDS.values():
        importlib.import_module(module_name).add_parser(sub)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    return int(args.func(args) or 0)
