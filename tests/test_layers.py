"""The import layers of STYLE.md §1 and DESIGN.md, and the one wall clock, enforced.

An **allowlist**: every module of ``qsconfig``, ``firmware_sim``, ``mission`` and ``quadsitl`` belongs to a
layer (``LAYERS``, keyed by module prefix, the longest key wins), and a layer names what its
modules may import. An import outside the list fails, and so does a module no key covers,
so a new package or top-level module gets a rule on purpose. Relative imports are resolved
against the importing module, and ``from pkg import mod`` counts as importing ``pkg.mod``.

From the standard library the pure layers get ``PURE_STDLIB``: all of it except the modules
that do I/O on the loop's behalf, run things concurrently, read a clock, draw randomness or
configure logging (``EFFECTFUL_STDLIB``); the edges get all of it (the link all but asyncio
and sockets, which are ``link/endpoint.py``'s).

The second rule: only ``quadsitl/runtime/clock.py`` reads the wall clock (``time.time``,
``time.monotonic``, ``time.perf_counter``, ``datetime.now``, ... called or passed as a
value). The logging edge (``quadsitl/log/``) and the durable writer take wall time from the
clock; the ground client's socket edge (``mission/client/udp.py``) reads calendar time for
MAVLink signing, as it is a program of its own that imports nothing of the vehicle. An asyncio
loop's own clock (``loop.time()``, peer expiry and retry timers) is not tracked here: it needs
a loop, and the layer rule keeps asyncio at the edges.

Renaming a package or moving a module means changing its key here: one line.
"""

from __future__ import annotations

import ast
import sys
from dataclasses import dataclass, field
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
PACKAGES = ("qsconfig", "firmware_sim", "mission", "quadsitl")

STDLIB = frozenset(sys.stdlib_module_names)
EFFECTFUL_STDLIB = frozenset({
    "asyncio", "socket", "selectors", "ssl", "socketserver", "http", "urllib", "ftplib",
    "smtplib", "xmlrpc", "threading", "_thread", "multiprocessing", "concurrent",
    "subprocess", "signal", "sched", "queue", "time", "random", "secrets", "logging",
})
PURE_STDLIB = STDLIB - EFFECTFUL_STDLIB

ANYTHING = "*"


@dataclass(frozen=True)
class Layer:
    """What a layer's modules may import: ``allow`` prefixes, minus ``deny`` sub-prefixes."""

    name: str
    allow: frozenset[str] = field(repr=False)
    deny: frozenset[str] = field(default=frozenset(), repr=False)

    def permits(self, name: str) -> bool:
        if any(_under(name, d) for d in self.deny):
            return False
        return ANYTHING in self.allow or any(_under(name, a) for a in self.allow)

    def plus(self, name: str, *allow: str, deny: tuple[str, ...] = ()) -> Layer:
        return Layer(name, self.allow | set(allow), (self.deny | set(deny)) - set(allow))


def _under(name: str, prefix: str) -> bool:
    return name == prefix or name.startswith(prefix + ".")


# The vehicle's pure core and what it may lean on (STYLE §1's table).
CORE_PACKAGES = (
    "quadsitl.estimation", "quadsitl.control", "quadsitl.guidance", "quadsitl.commander",
    "quadsitl.params", "quadsitl.metrics", "quadsitl.kernels",
)
# Leaves of firmware_sim that the stack may import: the bus contract, the one copy of the
# rotation helpers. mission imports nothing of firmware_sim.
SIM_LEAVES = ("firmware_sim.bus", "firmware_sim.rotations")

# The configuration loader: a leaf every package may import; it imports nothing of ours.
QSCONFIG = Layer("configuration loader", PURE_STDLIB | {"qsconfig", "pydantic", "pydantic_core", "yaml"})
SIM = Layer("simulator", PURE_STDLIB | {"firmware_sim", "qsconfig", "numpy", "scipy", "numba", "yaml"})
MISSION = Layer(
    "mission",
    PURE_STDLIB | {"mission", "qsconfig", "numpy", "scipy", "yaml"},
    deny=frozenset({"mission.client"}),
)
# mavlink_items.py converts to the wire: pymavlink's enum constants only.
MISSION_ITEMS = MISSION.plus("mission items", "pymavlink.dialects")
MISSION_CLIENT = MISSION.plus(
    "ground client", "mission.client", "pymavlink", "asyncio", "socket", "time",
)
CORE = Layer(
    "pure core",
    PURE_STDLIB | {"numpy", "scipy", "numba", "mission", "qsconfig", *SIM_LEAVES, *CORE_PACKAGES},
    deny=frozenset({"mission.client"}),
)
LINK = CORE.plus(
    "link", *(STDLIB - {"asyncio", "socket", "selectors"}), "pymavlink", "quadsitl.link",
)
LINK_ENDPOINT = LINK.plus("link endpoint", "asyncio", "socket")
# What turns files into a flight: the scenario and world files, built on the whole simulator.
SCENARIO = CORE.plus("scenario", "firmware_sim", "quadsitl.scenario", "quadsitl.world")
# the logging edge takes wall time from the clock, a leaf of the runtime
LOG = LINK.plus(
    "log", *STDLIB, "rerun", "matplotlib", "pyarrow", "tqdm", "quadsitl.log", "quadsitl.runtime.clock",
)
RUNTIME = SCENARIO.plus(
    "runtime", *STDLIB, "pymavlink", "rerun", "quadsitl.link", "quadsitl.log", "quadsitl.runtime",
)
# Campaigns sit beside `quadsitl fly`: the whole stack and the batch tools, never the CLI.
CAMPAIGN = RUNTIME.plus(
    "campaign", "quadsitl.campaign", "matplotlib", "pyarrow", "ray", "tqdm", "yaml",
)
CLI = Layer("composition root", frozenset({ANYTHING}))

# module prefix → layer; the longest matching key decides. `quadsitl.cli*` covers the
# top-level `cli.py` and `cli_*.py` as well as a `quadsitl/cli/` package.
LAYERS: dict[str, Layer] = {
    "qsconfig": QSCONFIG,
    "firmware_sim": SIM,
    "mission": MISSION,
    "mission.mavlink_items": MISSION_ITEMS,
    "mission.client": MISSION_CLIENT,
    "quadsitl.__init__": CORE,
    **{pkg: CORE for pkg in CORE_PACKAGES},
    "quadsitl.link": LINK,
    "quadsitl.link.endpoint": LINK_ENDPOINT,
    "quadsitl.scenario": SCENARIO,
    "quadsitl.world": SCENARIO,
    "quadsitl.log": LOG,
    "quadsitl.runtime": RUNTIME,
    "quadsitl.campaign": CAMPAIGN,
    "quadsitl.cli*": CLI,
    "quadsitl.__main__": CLI,
}

# The modules that may read the wall clock, and why.
WALL_CLOCK_READERS = {
    "quadsitl.runtime.clock": "pacing and calendar time: the vehicle's one clock",
    "mission.client.udp": "the ground client's socket edge: MAVLink signing counts calendar time",
}
WALL_CLOCK = frozenset({
    *(f"time.{f}" for f in (
        "time", "time_ns", "monotonic", "monotonic_ns", "perf_counter", "perf_counter_ns",
        "process_time", "process_time_ns", "thread_time", "thread_time_ns", "clock_gettime",
        "clock_gettime_ns", "localtime", "gmtime", "ctime", "asctime", "strftime",
    )),
    *(f"datetime.datetime.{f}" for f in ("now", "utcnow", "today")),
    "datetime.date.today",
})


def module_name(path: Path, root: Path = ROOT) -> str:
    """``quadsitl/log/tlog.py`` → ``quadsitl.log.tlog``; a package is ``pkg.__init__``."""
    return ".".join(path.relative_to(root).with_suffix("").parts)


def layer_of(module: str) -> Layer | None:
    def matches(key: str) -> bool:
        return module.startswith(key[:-1]) if key.endswith("*") else _under(module, key)

    keys = [k for k in LAYERS if matches(k)]
    return LAYERS[max(keys, key=len)] if keys else None


def _is_ours(name: str, root: Path) -> bool:
    base = root.joinpath(*name.split("."))
    return base.with_suffix(".py").is_file() or (base / "__init__.py").is_file()


def imports(path: Path, root: Path = ROOT) -> set[str]:
    """Every module ``path`` imports, absolute, relative imports resolved."""
    module = module_name(path, root)
    package = module.split(".")[:-1]  # a module's package; `pkg.__init__` → pkg
    tree = ast.parse(path.read_text(), filename=str(path))
    names: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            names.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom):
            if node.level:
                if node.level - 1 > len(package) - 1:
                    names.add("." * node.level + (node.module or ""))  # beyond the top: flagged
                    continue
                base = package[: len(package) - (node.level - 1)]
                source = ".".join(base + ([node.module] if node.module else []))
            else:
                source = node.module or ""
            subs = [f"{source}.{a.name}" for a in node.names]
            subs = [s for s in subs if _is_ours(s, root)]
            names.update(subs)
            if len(subs) < len(node.names):
                names.add(source)
    return names


def layer_violations(path: Path, root: Path = ROOT) -> list[str]:
    layer = layer_of(module_name(path, root))
    if layer is None:
        return [f"no layer rule covers {module_name(path, root)}: add its prefix to LAYERS"]
    return sorted(n for n in imports(path, root) if not layer.permits(n))


def wall_clock_reads(path: Path, root: Path = ROOT) -> list[str]:
    """The wall-clock functions ``path`` reads (called or referenced), unless it may."""
    if module_name(path, root) in WALL_CLOCK_READERS:
        return []
    tree = ast.parse(path.read_text(), filename=str(path))
    alias: dict[str, str] = {}  # local name → what it is
    found: set[str] = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            for a in node.names:
                if a.asname:
                    alias[a.asname] = a.name
                else:
                    alias[a.name.split(".")[0]] = a.name.split(".")[0]
        elif isinstance(node, ast.ImportFrom) and node.module in ("time", "datetime"):
            for a in node.names:
                full = f"{node.module}.{a.name}"
                if full in WALL_CLOCK or a.name == "*":
                    found.add(full)
                alias[a.asname or a.name] = full
    for node in ast.walk(tree):
        if isinstance(node, ast.Attribute):
            chain = []
            cur: ast.expr = node
            while isinstance(cur, ast.Attribute):
                chain.append(cur.attr)
                cur = cur.value
            if isinstance(cur, ast.Name) and cur.id in alias:
                full = ".".join([alias[cur.id], *reversed(chain)])
                if full in WALL_CLOCK:
                    found.add(full)
    return sorted(found)


def _product_modules() -> list[Path]:
    return [p for pkg in PACKAGES for p in sorted((ROOT / pkg).rglob("*.py"))]


_IDS = {"ids": lambda p: p.relative_to(ROOT).as_posix()}


@pytest.mark.parametrize("path", _product_modules(), **_IDS)
def test_module_respects_import_layers(path: Path) -> None:
    assert layer_violations(path) == [], f"{path.relative_to(ROOT)} imports across its layer"


@pytest.mark.parametrize("path", _product_modules(), **_IDS)
def test_only_the_clock_reads_the_wall_clock(path: Path) -> None:
    assert wall_clock_reads(path) == [], (
        f"{path.relative_to(ROOT)} reads the wall clock: take it from quadsitl.runtime.clock"
    )


def test_every_layer_key_covers_a_module() -> None:
    # after a move, the old key must go (or follow the module): a stale one would wait
    # silently for a new module of that name
    names = [module_name(p) for p in _product_modules()]
    for key in LAYERS:
        prefix = key[:-1] if key.endswith("*") else key
        assert any(n.startswith(prefix) for n in names), f"LAYERS key {key!r} covers no module"


def test_wall_clock_readers_exist() -> None:
    # A stale entry would hide nothing today but invites a wrong one tomorrow.
    for name in WALL_CLOCK_READERS:
        assert _is_ours(name, ROOT), f"{name} is listed as a wall-clock reader but is gone"


# ------------------------------------------------------------------ the checker, checked
# Each layer gets a planted module that imports one thing it must not; the checker must
# report exactly that import. A layer added to LAYERS without a plant fails the next test.

PLANTED: list[tuple[Layer, str, str, list[str]]] = [
    (QSCONFIG, "qsconfig/bad.py", "import pydantic\nfrom firmware_sim.bus import X\n",
     ["firmware_sim.bus"]),
    (QSCONFIG, "qsconfig/bad.py", "from mission.geo import GeoPoint\n", ["mission.geo"]),
    (SIM, "firmware_sim/bad.py", "import numpy\nfrom quadsitl.params import P\n",
     ["quadsitl.params"]),
    (SIM, "firmware_sim/bad.py", "import threading\n", ["threading"]),
    (MISSION, "mission/bad.py", "import yaml\nfrom firmware_sim import rigid_body\n",
     ["firmware_sim.rigid_body"]),
    (MISSION, "mission/bad.py", "from firmware_sim.bus import FixKind\nfrom qsconfig import from_mapping\n",
     ["firmware_sim.bus"]),
    (MISSION, "mission/bad.py", "from mission.client import upload\n", ["mission.client.upload"]),
    (MISSION, "mission/bad.py", "from pymavlink.dialects.v20 import common\n",
     ["pymavlink.dialects.v20"]),
    (MISSION_ITEMS, "mission/mavlink_items.py", "from pymavlink import mavutil\n",
     ["pymavlink"]),
    (MISSION_CLIENT, "mission/client/bad.py", "import asyncio\nfrom quadsitl.link import codec\n",
     ["quadsitl.link.codec"]),
    (CORE, "quadsitl/control/bad.py", "import asyncio\nfrom firmware_sim.rigid_body import X\n",
     ["asyncio", "firmware_sim.rigid_body"]),
    (CORE, "quadsitl/commander/bad.py", "import logging\nimport pymavlink\nimport rerun\n",
     ["logging", "pymavlink", "rerun"]),
    (CORE, "quadsitl/params.py", "from quadsitl.link import codec\n", ["quadsitl.link.codec"]),
    (CORE, "quadsitl/__init__.py", "from quadsitl.runtime import daemon\n",
     ["quadsitl.runtime.daemon"]),
    (LINK, "quadsitl/link/bad.py", "import asyncio\nfrom firmware_sim.simulator import S\n",
     ["asyncio", "firmware_sim.simulator"]),
    (LINK_ENDPOINT, "quadsitl/link/endpoint.py", "import asyncio\nimport rerun\n", ["rerun"]),
    (SCENARIO, "quadsitl/scenario.py", "import asyncio\nfrom firmware_sim import simulator\n",
     ["asyncio"]),
    (LOG, "quadsitl/log/bad.py", "import rerun\nfrom quadsitl.runtime.daemon import D\n",
     ["quadsitl.runtime.daemon"]),
    (RUNTIME, "quadsitl/runtime/bad.py", "import asyncio\nfrom quadsitl.campaign import runner\n",
     ["quadsitl.campaign.runner"]),
    (CAMPAIGN, "quadsitl/campaign/bad.py", "import ray\nfrom quadsitl.cli_fly import run\n",
     ["quadsitl.cli_fly"]),
    (CAMPAIGN, "quadsitl/campaign/bad.py", "from quadsitl.cli.fly import run\n",
     ["quadsitl.cli.fly"]),
]


def _plant(root: Path, rel: str, source: str) -> Path:
    path = root / rel
    path.parent.mkdir(parents=True, exist_ok=True)
    for parent in path.relative_to(root).parents:  # packages, so `from pkg import mod` resolves
        if parent != Path("."):
            (root / parent / "__init__.py").touch()
    path.write_text(source)
    return path


def _plant_siblings(root: Path) -> None:
    # the modules the planted imports name, so `from pkg import mod` is known as a module
    for rel in ("quadsitl/params.py", "quadsitl/link/codec.py", "quadsitl/runtime/daemon.py",
                "quadsitl/campaign/runner.py", "quadsitl/cli_fly.py", "quadsitl/cli/fly.py",
                "firmware_sim/rigid_body.py", "firmware_sim/simulator.py",
                "mission/client/upload.py"):
        if not (root / rel).exists():
            _plant(root, rel, "")


@pytest.mark.parametrize(("layer", "rel", "source", "expected"), PLANTED,
                         ids=[f"{p[0].name}:{p[1]}" for p in PLANTED])
def test_layer_checker_reports_a_planted_violation(
    tmp_path: Path, layer: Layer, rel: str, source: str, expected: list[str]
) -> None:
    _plant_siblings(tmp_path)
    path = _plant(tmp_path, rel, source)
    assert layer_of(module_name(path, tmp_path)) is layer
    assert layer_violations(path, tmp_path) == expected


def test_every_layer_has_a_planted_violation() -> None:
    planted = {layer.name for layer, *_ in PLANTED}
    ruled = {layer.name for layer in LAYERS.values() if ANYTHING not in layer.allow}
    assert ruled <= planted, f"layers without a planted violation: {sorted(ruled - planted)}"


def test_layer_checker_resolves_relative_imports(tmp_path: Path) -> None:
    _plant_siblings(tmp_path)
    path = _plant(
        tmp_path, "quadsitl/control/gpi/bad.py",
        "from . import design\nfrom ..model import M\nfrom ...runtime import daemon\n"
        "from ...link.codec import encode\n",
    )
    _plant(tmp_path, "quadsitl/control/gpi/design.py", "")
    _plant(tmp_path, "quadsitl/control/model.py", "")
    assert imports(path, tmp_path) == {
        "quadsitl.control.gpi.design", "quadsitl.control.model", "quadsitl.runtime.daemon",
        "quadsitl.link.codec",
    }
    assert layer_violations(path, tmp_path) == ["quadsitl.link.codec", "quadsitl.runtime.daemon"]
    # in a package's __init__, `.` is the package itself
    init = _plant(tmp_path, "quadsitl/control/__init__.py",
                  "from .model import M\nfrom .. import params\n")
    assert imports(init, tmp_path) == {"quadsitl.control.model", "quadsitl.params"}
    beyond = _plant(tmp_path, "mission/bad.py", "from ... import x\n")
    assert layer_violations(beyond, tmp_path) == ["..."]


def test_layer_checker_reports_a_module_no_rule_covers(tmp_path: Path) -> None:
    path = _plant(tmp_path, "quadsitl/newthing.py", "import math\n")
    assert layer_violations(path, tmp_path) == [
        "no layer rule covers quadsitl.newthing: add its prefix to LAYERS"
    ]


@pytest.mark.parametrize(("source", "expected"), [
    ("import time\nt = time.time()\n", ["time.time"]),
    ("import time\ndef f(now=time.monotonic):\n    return now()\n", ["time.monotonic"]),
    ("import time as t\nx = t.perf_counter_ns()\n", ["time.perf_counter_ns"]),
    ("from time import monotonic as mono\n", ["time.monotonic"]),
    ("from time import *\n", ["time.*"]),
    ("import datetime\nd = datetime.datetime.now()\n", ["datetime.datetime.now"]),
    ("from datetime import datetime, date\na = datetime.utcnow()\nb = date.today()\n",
     ["datetime.date.today", "datetime.datetime.utcnow"]),
    ("import time\ntime.sleep(0.1)\nfrom datetime import timedelta\n", []),
], ids=["call", "default-argument", "alias", "from-import", "star", "datetime", "date"
        , "not-a-read"])
def test_wall_clock_checker_reports_a_planted_read(
    tmp_path: Path, source: str, expected: list[str]
) -> None:
    path = _plant(tmp_path, "quadsitl/log/bad.py", source)
    assert wall_clock_reads(path, tmp_path) == expected


def test_wall_clock_checker_lets_the_clock_read_it(tmp_path: Path) -> None:
    path = _plant(tmp_path, "quadsitl/runtime/clock.py", "import time\nt = time.monotonic()\n")
    assert wall_clock_reads(path, tmp_path) == []
