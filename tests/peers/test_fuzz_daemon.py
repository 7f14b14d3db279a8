"""The README's ``python bench/bench_fuzz_link.py --count 1000000``, run with 10⁴ datagrams
(its ``main`` with that argv, in this process) against ``quadsitl up`` with a signing key
(instance 29): no crash, no traceback, and nothing of the vehicle changed by what it sent; the
figures it prints say the same."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

pytestmark = pytest.mark.peer
BENCH = Path(__file__).resolve().parents[2] / "bench" / "bench_fuzz_link.py"


def _bench():
    spec = importlib.util.spec_from_file_location("bench_fuzz_link", BENCH)
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    return mod


def test_ten_thousand_fuzzed_datagrams_against_the_daemon(capsys):
    r = _bench().main(["--count", "10000", "--seed", "3", "--rate", "4000", "--instance", "29"])
    report = capsys.readouterr().out
    assert re.search(r"^fuzzed 10000 datagrams in [\d.]+ s \(\d+/s\), signing on, kinds \{", report, re.M), report
    assert re.search(r"^crashes 0 \(alive at the end: True, exit code 0, tracebacks 0\)$", report, re.M), report
    assert re.search(r"^state changes: params none \(\d+ read before, \d+ after\), mission count 0 -> 0, "
                     r"armed/mode none, STATUSTEXTs \d+$", report, re.M), report
    assert r["crashes"] == 0 and r["alive"] and r["tracebacks"] == 0, report
    assert r["returncode"] == 0, report  # it also stopped cleanly on SIGTERM
    assert r["kinds"]["valid"] > 6000 and r["kinds"]["oversized"] > 0
    assert r["params_changed"] == [] and r["param_count"][0] == r["param_count"][1] > 40, report
    assert r["mission_count"] == (0, 0) and r["mode_changes"] == [], report
    assert r["heartbeats"] >= 2, report  # the monitor kept hearing the vehicle throughout
