"""The import layers of STYLE.md §1, enforced: a broken layer fails CI, not review."""

from __future__ import annotations

import ast
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]

STDLIB_FORBIDDEN_IN_CORE = {"asyncio", "socket", "time", "random", "pymavlink", "rerun", "logging"}
PURE_CORE = ("estimation", "control", "guidance", "commander")
# Leaves of firmware_sim that quadsitl may import (the bus contract, the one copy of the
# rotation helpers); mission imports nothing of firmware_sim. Every package may import the
# configuration loader, qsconfig, which imports nothing of ours.
SIM_LEAVES = ("firmware_sim.bus", "firmware_sim.rotations")


def _imports(path: Path) -> set[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module and node.level == 0:
            names.add(node.module)
    return names


def _top(name: str) -> str:
    return name.split(".")[0]


def _files(package: str) -> list[Path]:
    return sorted((ROOT / package).rglob("*.py"))


def _violations(path: Path, root: Path = ROOT) -> list[str]:
    rel = path.relative_to(root).as_posix()
    parts = rel.split("/")
    bad = []
    for name in _imports(path):
        top = _top(name)
        if parts[0] == "qsconfig":
            if top in {"quadsitl", "mission", "firmware_sim"}:
                bad.append(name)
        elif parts[0] == "firmware_sim":
            if top in {"quadsitl", "mission", "pymavlink", "rerun", "asyncio", "socket"}:
                bad.append(name)
        elif parts[0] == "mission":
            in_client = len(parts) > 1 and parts[1] == "client"
            if top in {"quadsitl", "rerun", "firmware_sim"}:
                bad.append(name)
            elif not in_client and top in {"pymavlink", "asyncio", "socket"}:
                # mavlink_items.py may use pymavlink's enum constants only
                if not (rel == "mission/mavlink_items.py" and name.startswith("pymavlink.dialects")):
                    bad.append(name)
        elif parts[0] == "quadsitl":
            sub = parts[1] if len(parts) > 2 else ""
            if sub in PURE_CORE or rel in ("quadsitl/params.py", "quadsitl/config.py"):
                if top in STDLIB_FORBIDDEN_IN_CORE:
                    bad.append(name)
                if top == "firmware_sim" and name not in SIM_LEAVES:
                    bad.append(name)
                if name.startswith("mission.client"):
                    bad.append(name)
            elif sub == "link":
                if top == "asyncio" and rel != "quadsitl/link/endpoint.py":
                    bad.append(name)
                if top == "firmware_sim" and name not in SIM_LEAVES:
                    bad.append(name)
    return bad


@pytest.mark.parametrize(
    "path",
    [p for pkg in ("qsconfig", "firmware_sim", "mission", "quadsitl") for p in _files(pkg)],
    ids=lambda p: p.relative_to(ROOT).as_posix(),
)
def test_module_respects_import_layers(path: Path) -> None:
    assert _violations(path) == [], f"{path.relative_to(ROOT)} imports across its layer"


def test_layer_checker_catches_a_violation(tmp_path: Path) -> None:
    # Given a fake pure-core module that imports asyncio and a simulator internal,
    # the checker must flag both.
    mod = tmp_path / "quadsitl" / "control" / "bad.py"
    mod.parent.mkdir(parents=True)
    mod.write_text("import asyncio\nfrom firmware_sim.rigid_body import X\n")
    assert sorted(_violations(mod, root=tmp_path)) == ["asyncio", "firmware_sim.rigid_body"]


def test_layer_checker_keeps_mission_off_the_simulator(tmp_path: Path) -> None:
    # mission validates its own references through qsconfig; any firmware_sim import is flagged.
    mod = tmp_path / "mission" / "bad.py"
    mod.parent.mkdir(parents=True)
    mod.write_text("from firmware_sim.bus import FixKind\nfrom qsconfig import from_mapping\n")
    assert _violations(mod, root=tmp_path) == ["firmware_sim.bus"]
