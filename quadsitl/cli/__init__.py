"""Command-line entry point: ``quadsitl <command> ...`` (also ``python -m quadsitl``).

The composition root. Each command lives in its own module of this package, which provides
``add_parser(subparsers)`` and ``run(args) -> int`` and imports its heavy dependencies
inside ``run`` so that ``quadsitl --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib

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
