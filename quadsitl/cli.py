"""Command-line entry point: ``quadsitl <command> ...``.

The composition root. Each command lives in its own module, which provides
``add_parser(subparsers)`` and ``run(args) -> int`` and imports its heavy dependencies
inside ``run`` so that ``quadsitl --help`` stays fast.
"""

from __future__ import annotations

import argparse
import importlib
import sys

# command name → module implementing it
COMMANDS: dict[str, str] = {
    "up": "quadsitl.cli_up",
    "fly": "quadsitl.cli_fly",
    "mission": "quadsitl.cli_mission",
    "report": "quadsitl.cli_report",
    "campaign": "quadsitl.cli_campaign",
    "key": "quadsitl.cli_key",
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


if __name__ == "__main__":
    sys.exit(main())
