"""TFL's per-tick entry (``step_wrench``: the wrench as floats, the compiled step on its arena,
the ``ControlOutput`` built when read) flies the same bits as the Python kernels.

Path flights (a circle on motion capture, a closed spline, the paper's quartic in wind with a
1.4 s fix dropout, past the estimator's timeout: holds and a re-engagement, then a weak rotor:
rotor saturation; the circle on GPS) flown with ``QUADSITL_JIT=0`` (the Python
kernels, every message built) and compiled: every rotor command and every message the stack
reads (``FlightStack.output``) equal (``==``), and the compiled flight's messages built only
when read. And ``step`` is ``step_wrench`` then ``last_output``.
"""

from __future__ import annotations

import sys
from pathlib import Path

import pytest

from quadsitl.control.tfl import TflController
from quadsitl.runtime.flight import fly

sys.path.insert(0, str(Path(__file__).parents[1]))
from plant import example_flight

WIND = {"steady_ned_m_s": [3.0, -2.0, 0.2], "dryden": {"intensity_m_s": 0.5, "length_scale_m": 100.0, "airspeed_m_s": 5.0}}
FAULTS = [{"kind": "sensor_dropout", "sensor": "position", "start_s": 1.5, "end_s": 2.9},
          {"kind": "rotor_thrust_loss", "rotor_index": 1, "fraction": 0.1, "start_s": 3.0}]
GPS = {"vehicle_overrides": {"sensors": {"position_source": "gps"}}}

# (scenario, keys changed, seconds flown)
FLIGHTS = {
    "circle": ("tfl-circle.yaml", {}, 4.0),
    "spline": ("tfl-spline.yaml", {}, 4.0),
    "paper-in-wind-dropout": ("tfl-paper.yaml", {"wind": WIND, "faults": FAULTS}, 5.0),
    "circle-gps": ("tfl-circle.yaml", GPS, 4.0),
}


def _fly(monkeypatch, jit: bool, name: str) -> tuple[list, int, int]:
    monkeypatch.setenv("QUADSITL_JIT", "1" if jit else "0")
    flight = example_flight(*FLIGHTS[name])
    stack = flight.es.stack
    ctrl = stack.controllers[flight.controller]
    assert isinstance(ctrl, TflController) and (ctrl._A is not None) == jit
    seen: list = []
    lazy = [0, 0]  # ticks whose message was not built by the step, ticks the stack read it
    control, step_wrench = stack.control_thrusts, ctrl.step_wrench

    def counted(t_us, est, ref):
        w = step_wrench(t_us, est, ref)
        lazy[0] += ctrl._last is None
        return w

    def record(t_us, setpoint):
        thrusts = control(t_us, setpoint)
        seen.append((thrusts, stack.output))
        return thrusts

    ctrl.step_wrench = counted  # type: ignore[method-assign]
    stack.control_thrusts = record  # type: ignore[method-assign]
    fly(flight)
    return seen, lazy[0], len(seen)


@pytest.mark.parametrize("name", sorted(FLIGHTS))
def test_flights_compiled_equal_the_python_kernels(monkeypatch, name: str) -> None:
    python, _, _ = _fly(monkeypatch, False, name)
    kernel, lazy, ticks = _fly(monkeypatch, True, name)
    assert lazy > ticks // 2  # the kernel flew most ticks, their messages built when read
    assert len(python) == len(kernel)
    for i, (a, b) in enumerate(zip(python, kernel)):
        assert a == b, f"tick {i}"


def test_step_is_step_wrench_then_its_message(monkeypatch) -> None:
    """Two controllers on the same ticks: ``step`` on one, ``step_wrench`` then
    ``last_output`` on the other (read at every tick, or only at every third)."""
    seen: list = []
    flight = example_flight(*FLIGHTS["paper-in-wind-dropout"])
    ctrl = flight.es.stack.controllers[flight.controller]
    step_wrench = ctrl.step_wrench
    ctrl.step_wrench = lambda t, e, r: (seen.append((t, e, r)), step_wrench(t, e, r))[1]  # type: ignore[method-assign]
    fly(flight)
    a, b = (example_flight(*FLIGHTS["paper-in-wind-dropout"]).es.stack.controllers["tfl"] for _ in range(2))
    assert isinstance(a, TflController) and isinstance(b, TflController)
    a.engage(*seen[0][:2], 0.0)
    b.engage(*seen[0][:2], 0.0)
    for i, (t, e, r) in enumerate(seen):
        out = a.step(t, e, r)
        w = b.step_wrench(t, e, r)
        assert w == (out.wrench.thrust_n, *out.wrench.torque_frd_n_m)
        if i % 3 == 0:
            assert b.last_output() == out, f"tick {i}"
