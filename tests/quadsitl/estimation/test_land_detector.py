"""Landing and ground detection from the estimate and the commanded thrust (issue 17).

The daemon's own wiring flown in lockstep (``Daemon`` built, never started): take off, hold,
land. The detector (``estimation/land_detector.py``) is judged against the simulator's truth,
which only this test reads: never "on the ground" in the air, and the touchdown detected
within a bounded time of the true one. A static check keeps the truth out of the stack.
"""

from __future__ import annotations

import ast
from pathlib import Path

from quadsitl.runtime.daemon import Daemon, DaemonConfig

ROOT = Path(__file__).resolve().parents[3]
# Where the simulator's truth may be read: the runtime's wiring of the embedded simulator, the
# daemon's SIM_STATE stream for test peers, logging, and the scoring of `quadsitl fly`/campaigns.
TRUTH_READERS = {
    "quadsitl/runtime/embedded.py", "quadsitl/runtime/flight.py", "quadsitl/runtime/daemon.py",
    "quadsitl/log/sample.py", "quadsitl/log/reference_polyline.py", "quadsitl/runtime/wiring.py",
}
TRUTH_READER_DIRS = ("quadsitl/campaign/",)


def _fly_and_land(**cfg) -> tuple[list[tuple[float, bool, bool, float]], Daemon]:
    d = Daemon(DaemonConfig(speed=None, instance=91, boot_targets=((), ()), **cfg))
    es, cmdr = d.es, d.commander
    rows = []

    def run(seconds: float) -> None:
        end = es.t_us + round(seconds * 1e6)
        while es.t_us < end:
            es.run_until(es.t_us + 20_000)
            d.link.tick(es.t_us)
            rows.append((es.t_us * 1e-6, d.view.on_ground, es.truth.on_ground, -es.truth.pos_ned_m[2]))

    run(3.0)
    assert cmdr.arm(es.t_us).ok and cmdr.takeoff(es.t_us, 5.0).ok
    run(12.0)
    assert cmdr.land(es.t_us).ok
    run(15.0)
    return rows, d


def test_detector_follows_the_true_ground_contact_and_lands_the_vehicle() -> None:
    rows, d = _fly_and_land()
    lifted = [r for r in rows if r[3] > 0.3]
    assert lifted, "the vehicle never left the ground"
    assert not any(est for _, est, _, _ in lifted), "the detector said 'on the ground' in the air"
    t_lift = lifted[0][0]
    t_detect = next(t for t, est, _, _ in rows if t > t_lift and est)
    # the true touchdown: the start of the contact that lasts (the first touch may bounce)
    t_touch = max(t for (t, _, truth, _), prev in zip(rows[1:], rows) if truth and not prev[2])
    assert all(truth for t, est, truth, _ in rows if t >= t_detect), "detected before the last touchdown"
    # measured 1.24 s: the estimate's vertical speed settles under 0.25 m/s about a second
    # after the touchdown, then the three stages of 0.1 s each
    assert 0.0 <= t_detect - t_touch < 2.0, (t_touch, t_detect)
    assert not d.commander.armed  # landed, then disarmed after COM_DISARM_LAND


def test_the_stack_does_not_read_the_simulators_truth() -> None:
    bad = []
    for path in sorted((ROOT / "quadsitl").rglob("*.py")):
        rel = path.relative_to(ROOT).as_posix()
        if rel in TRUTH_READERS or rel.startswith(TRUTH_READER_DIRS):
            continue
        tree = ast.parse(path.read_text(), filename=rel)
        for node in ast.walk(tree):
            if isinstance(node, ast.Attribute) and node.attr in ("truth", "on_ground") \
                    and isinstance(node.value, ast.Attribute) and node.value.attr == "truth":
                bad.append(f"{rel}:{node.lineno}")
            if isinstance(node, ast.Attribute) and node.attr == "truth" and not rel.startswith("quadsitl/cli"):
                bad.append(f"{rel}:{node.lineno}: .truth")
            if isinstance(node, ast.ImportFrom) and node.module in ("firmware_sim.simulator",) \
                    and not rel.startswith(("quadsitl/cli", "quadsitl/runtime/")):  # the runtime wires it
                bad.append(f"{rel}:{node.lineno}: imports {node.module}")
            if isinstance(node, ast.ImportFrom) and node.module == "firmware_sim.bus" \
                    and any(a.name == "TrueState" for a in node.names):
                bad.append(f"{rel}:{node.lineno}: imports TrueState")
    assert not bad, bad
