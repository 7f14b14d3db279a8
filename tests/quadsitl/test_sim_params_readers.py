"""The SIM_* parameters (and SYS_FAILURE_EN) change the simulated world only: the flight stack
never reads them. Checked twice: no module outside the runtime's simulator wiring names them
(static), and in a flight every read of one comes from that wiring (dynamic)."""

from __future__ import annotations

import ast
import re
import sys
from pathlib import Path

from quadsitl.params import SIM_PARAMS, ParamTable

ROOT = Path(__file__).resolve().parents[2]
READERS = {"quadsitl/params.py", "quadsitl/runtime/sim_params.py", "quadsitl/runtime/failure_injection.py"}
READER_MODULES = {"quadsitl.runtime.sim_params", "quadsitl.runtime.failure_injection"}
NAMES = tuple(s.name for s in SIM_PARAMS)


# a parameter's name as a word of a string (SIM_STATE, the MAVLink message, is no parameter)
_NAME_RE = re.compile(r"\b(" + "|".join(map(re.escape, NAMES)) + r")\b")


def _mentions(path: Path) -> list[str]:
    tree = ast.parse(path.read_text(), filename=str(path))
    return [n.value for n in ast.walk(tree)
            if isinstance(n, ast.Constant) and isinstance(n.value, str) and _NAME_RE.search(n.value)]


def test_only_the_simulator_wiring_names_sim_parameters() -> None:
    assert all(n.startswith("SIM_") or n == "SYS_FAILURE_EN" for n in NAMES)
    bad = {}
    for path in sorted((ROOT / "quadsitl").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel not in READERS and (found := _mentions(path)):
            bad[rel] = found
    assert bad == {}


def test_in_flight_only_the_simulator_wiring_reads_them(monkeypatch) -> None:
    from quadsitl.runtime.daemon import Daemon, DaemonConfig

    readers: set[str] = set()
    original = ParamTable.get

    def get(self, name: str) -> float:
        if name in NAMES:
            frame = sys._getframe(1)
            while frame.f_globals["__name__"] == "quadsitl.params":  # get_int → get
                frame = frame.f_back
            readers.add(frame.f_globals["__name__"])
        return original(self, name)

    monkeypatch.setattr(ParamTable, "get", get)
    d = Daemon(DaemonConfig(speed=None, instance=91, boot_targets=((), ())))
    d.params.set("SIM_WIND_SPD", 3.0)
    d._param_changed("SIM_WIND_SPD", 3.0)
    es, cmdr = d.es, d.commander
    es.run_until(2_000_000)
    assert cmdr.arm(es.t_us).ok and cmdr.takeoff(es.t_us, 3.0).ok
    es.run_until(8_000_000)
    assert -es.truth.pos_ned_m[2] > 2.0  # it flew, in the wind
    assert readers and readers <= READER_MODULES, readers
