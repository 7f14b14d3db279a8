"""The fuzz bench's short run (10⁴ datagrams) against ``quadsitl up`` with a signing key
(instance 29): no crash, no traceback, and nothing of the vehicle changed by what it sent."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import pytest

pytestmark = pytest.mark.peer
BENCH = Path(__file__).resolve().parents[2] / "bench" / "bench_fuzz_link.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_fuzz_link", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_ten_thousand_fuzzed_datagrams_against_the_daemon():
    lines: list[str] = []
    r = _bench().run(10_000, seed=3, rate=4000.0, instance=29, signing=True, out=lines.append)
    report = "\n".join(lines)
    assert r["crashes"] == 0 and r["alive"] and r["tracebacks"] == 0, report
    assert r["returncode"] == 0, report  # it also stopped cleanly on SIGTERM
    assert r["kinds"]["valid"] > 6000 and r["kinds"]["oversized"] > 0
    assert r["params_changed"] == [] and r["param_count"][0] == r["param_count"][1] > 40, report
    assert r["mission_count"] == (0, 0) and r["mode_changes"] == [], report
    assert r["heartbeats"] >= 2, report  # the monitor kept hearing the vehicle throughout
