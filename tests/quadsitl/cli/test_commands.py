"""The `quadsitl` command: every subcommand is registered and documented."""

from __future__ import annotations

import subprocess
import sys

import pytest

from quadsitl.cli import COMMANDS, build_parser


def test_every_command_is_registered() -> None:
    parser = build_parser()
    sub = next(a for a in parser._actions if a.dest == "command")
    assert set(sub.choices) == set(COMMANDS) == {"up", "fly", "mission", "report", "campaign", "key"}


@pytest.mark.parametrize("command", sorted(COMMANDS))
def test_each_command_has_help(command: str) -> None:
    out = subprocess.run([sys.executable, "-m", "quadsitl.cli", command, "--help"],
                         capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("usage: quadsitl " + command)


@pytest.mark.parametrize("module", ["quadsitl", "quadsitl.cli"])
def test_python_dash_m_runs_the_command(module: str) -> None:
    out = subprocess.run([sys.executable, "-m", module, "key", "--help"],
                         capture_output=True, text=True, timeout=60, check=False)
    assert out.returncode == 0, out.stderr
    assert out.stdout.startswith("usage: quadsitl key")
    bad = subprocess.run([sys.executable, "-m", module, "no-such-verb"],
                         capture_output=True, text=True, timeout=60, check=False)
    assert bad.returncode == 2 and "invalid choice" in bad.stderr
