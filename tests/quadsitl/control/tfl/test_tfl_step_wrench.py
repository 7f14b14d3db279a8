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

from mission.paths import Circle, MotionCommand, MotionMode, PathReference, PiecewiseProfile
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


def test_the_remembered_motion_is_motion_at() -> None:
    """``_load_motion`` keeps (mode, value) only where ``motion_at`` does not depend on the
    time; else the step asks ``motion_at``: the same (mode, value) at every time."""
    ctrl = example_flight(*FLIGHTS["circle"]).es.stack.controllers["tfl"]
    assert isinstance(ctrl, TflController)
    commands = [MotionCommand(mode=MotionMode.POINT, target_s_m=3.0),
                MotionCommand(mode=MotionMode.SPEED, speed=PiecewiseProfile(values=(1.5,))),
                MotionCommand(mode=MotionMode.SPEED, speed=PiecewiseProfile(breaks_s=(1.0,), values=(1.0, -0.5))),
                MotionCommand(mode=MotionMode.ACCEL, accel=PiecewiseProfile(values=(0.2,))),
                MotionCommand(mode=MotionMode.ACCEL, accel=PiecewiseProfile(breaks_s=(0.5, 2.0), values=(0.1, 0.0, -0.1)))]
    path = Circle(center_ned_m=(0.0, 0.0, -2.0), radius_m=5.0)
    for m in commands:
        ref = PathReference(path=path, motion=m, start_t_s=0.3)
        ctrl._load_motion(m)
        breaks = (m.speed if m.mode is MotionMode.SPEED else m.accel).breaks_s
        assert (ctrl._motion_const is None) == (m.mode is not MotionMode.POINT and bool(breaks))
        for t_s in (0.0, 0.4, 0.9, 1.31, 1.5, 2.5, 10.0):
            assert (ctrl._motion_const or ref.motion_at(t_s)) == ref.motion_at(t_s)
