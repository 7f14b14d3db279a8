"""The README's ``python bench/bench_kernels.py`` (short) and ``pip install -e ".[bench]" &&
python bench/bench_rotorpy.py``: RotorPy is the bench extra's, not the test extra's (it pulls
in pandas, gymnasium and cvxopt), so the second is checked in parts: the extra pins what the
script needs, the script without RotorPy stops with the install command, and its quadsitl half
flies the circle with each controller. No timing thresholds: the figures belong to the benches."""

from __future__ import annotations

import math
import re
import runpy
import subprocess
import sys
import tomllib
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]
NUM = r"(-?[\d.]+|inf)"


def test_bench_kernels_short() -> None:
    proc = subprocess.run([sys.executable, "bench/bench_kernels.py", "--seconds", "1", "--repeat", "1"], cwd=ROOT,
                          capture_output=True, text=True, timeout=240, check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    out = proc.stdout
    assert re.search(r"^rotorpy_circle\.yaml \[pid\], 1 s: 500 controller steps, \d+ estimator calls", out, re.M), out
    pid = dict(re.findall(rf"^  pid (step|step_wrench)\s+{NUM}$", out, re.M))
    assert set(pid) == {"step", "step_wrench"}, out
    stages = {k.strip(): (float(v), int(n)) for k, v, n in re.findall(rf"^  estimator (.+?)\s+{NUM}\s+\((\d+) calls\)$", out, re.M)}
    assert {"estimate", "on_imu (propagates)", "on_position", "on_baro", "on_mag"} <= set(stages), out
    assert stages["estimate"][1] == 250  # 250 Hz for 1 s
    tick = dict((k.strip(), float(v)) for k, v in re.findall(rf"^  tick (.+?)\s+{NUM}$", out, re.M))
    assert set(tick) == {"physics_step (one compiled call)", "step_thrusts (the physics tick)",
                         "Helix.sample"}, out
    assert re.search(r"^gpi-helix\.yaml \[gpi\], 1 s: 500 controller steps$", out, re.M), out
    gpi = dict(re.findall(rf"^  gpi (step|step_wrench)\s+{NUM}$", out, re.M))
    assert set(gpi) == {"step", "step_wrench"}, out
    assert re.search(r"^tfl-circle\.yaml \[tfl\], 1 s: 500 controller steps$", out, re.M), out
    tfl = dict(re.findall(rf"^  tfl (step|step_wrench)\s+{NUM}$", out, re.M))
    assert set(tfl) == {"step", "step_wrench"}, out
    for v in [float(x) for x in (*pid.values(), *gpi.values(), *tfl.values())] + [v for v, _ in stages.values()] + list(tick.values()):
        assert math.isfinite(v), out


def test_the_bench_extra_pins_rotorpy_and_the_test_extra_does_not_carry_it() -> None:
    extras = tomllib.loads((ROOT / "pyproject.toml").read_text())["project"]["optional-dependencies"]
    assert extras["bench"] == ["rotorpy==3.0.0"]
    assert not any(d.startswith("rotorpy") for d in extras["test"])


def test_without_rotorpy_the_script_says_how_to_install_it() -> None:
    code = ("import sys, runpy; sys.modules['rotorpy'] = None; sys.argv = ['bench_rotorpy.py', '--repeat', '1'];"
            "runpy.run_path('bench/bench_rotorpy.py', run_name='__main__')")
    proc = subprocess.run([sys.executable, "-c", code], cwd=ROOT, capture_output=True, text=True, timeout=120, check=False)
    assert proc.returncode == 1
    assert 'RotorPy is not installed' in proc.stderr and 'pip install -e ".[bench]"' in proc.stderr, proc.stderr


@pytest.mark.parametrize("ctrl", ["pid", "gpi", "tfl"])
def test_the_quadsitl_half_flies_the_circle(ctrl: str) -> None:
    bench = runpy.run_path(str(ROOT / "bench/bench_rotorpy.py"))
    m = bench["quadsitl_flight"](ctrl, 1.0)()
    assert m["controller"] == ctrl and not m["crashed"] and m["sim_s"] == pytest.approx(1.0)
