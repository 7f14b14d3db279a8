"""pyproject's package data: every data file the packages read ships in a built wheel, and no
pattern names files that do not exist (a non-editable install would miss them silently)."""

from __future__ import annotations

import tomllib
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DATA_SUFFIXES = {".yaml", ".yml", ".plan", ".json", ".txt"}


def _package_data() -> dict[str, list[str]]:
    with open(ROOT / "pyproject.toml", "rb") as f:
        return tomllib.load(f)["tool"]["setuptools"]["package-data"]


def test_every_pattern_matches_files() -> None:
    for package, patterns in _package_data().items():
        for pattern in patterns:
            assert list((ROOT / package).glob(pattern)), f"{package}: {pattern} matches nothing"


def test_every_data_file_is_package_data() -> None:
    data = _package_data()
    for package in ("quadsitl", "firmware_sim", "mission", "qsconfig"):
        shipped = {p for pattern in data.get(package, []) for p in (ROOT / package).glob(pattern)}
        on_disk = {p for p in (ROOT / package).rglob("*")
                   if p.suffix in DATA_SUFFIXES and "__pycache__" not in p.parts}
        missing = sorted(str(p.relative_to(ROOT)) for p in on_disk - shipped)
        assert not missing, f"data files not in [tool.setuptools.package-data]: {missing}"
