"""GPI on the helix, flown through ``quadsitl fly … --json`` (issue 3's acceptance flights)."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
EXAMPLES = ROOT / "mission" / "examples"


def _fly(name: str, *extra: str) -> dict:
    proc = subprocess.run(
        [sys.executable, "-m", "quadsitl.cli", "fly", str(EXAMPLES / name), "--json", *extra],
        capture_output=True, text=True, timeout=120, cwd=ROOT, check=False,
    )
    assert proc.returncode == 0, proc.stderr
    return json.loads(proc.stdout)


@pytest.mark.timeout(120)
def test_clean_helix_tracks_within_half_a_millimetre():
    m = _fly("gpi-helix.yaml")
    assert m["controller"] == "gpi"
    assert not m["crashed"]
    assert m["rms_pos_err_m"] <= 0.0005  # flown: 0.143 mm RMS


@pytest.mark.timeout(120)
def test_disturbed_helix_tracks_within_three_and_a_half_centimetres():
    m = _fly("gpi-helix-disturbed.yaml")
    assert not m["crashed"]
    assert m["rms_pos_err_m"] <= 0.035  # flown: 11.5 mm RMS
    assert m["status"] == "ok"
