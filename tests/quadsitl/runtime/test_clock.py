"""Pacing against absolute deadlines: no drift, missed deadlines counted, lockstep never waits."""

from __future__ import annotations

import pytest

from quadsitl.runtime.clock import Pacer, parse_speed


class FakeClock:
    def __init__(self) -> None:
        self.t = 100.0

    def __call__(self) -> float:
        return self.t


def test_real_time_waits_until_the_absolute_deadline() -> None:
    clock = FakeClock()
    pacer = Pacer(1.0, now=clock)
    assert pacer.delay_s(10_000) == pytest.approx(0.010)
    clock.t += 0.004  # work took 4 ms
    assert pacer.delay_s(10_000) == pytest.approx(0.006)


def test_no_drift_over_many_chunks() -> None:
    # Each chunk costs 0.3 ms of work, then the pacer's delay is slept exactly.
    clock = FakeClock()
    pacer = Pacer(2.0, now=clock)
    for k in range(1, 10_001):
        clock.t += 0.0003
        clock.t += pacer.delay_s(k * 1000)  # 1 ms of simulated time per chunk
    # 10 s simulated at 2× is exactly 5 s of wall time, whatever the rounding of each sleep.
    assert clock.t - 100.0 == pytest.approx(5.0, abs=1e-9)
    assert pacer.missed_deadlines == 0


def test_late_chunks_are_counted_as_missed_deadlines() -> None:
    clock = FakeClock()
    pacer = Pacer(1.0, tolerance_s=0.001, now=clock)
    clock.t += 0.050  # 50 ms of work for 10 ms of simulated time
    assert pacer.delay_s(10_000) == 0.0
    assert pacer.missed_deadlines == 1
    assert pacer.max_lateness_s == pytest.approx(0.040)


def test_lockstep_never_waits() -> None:
    clock = FakeClock()
    pacer = Pacer(None, now=clock)
    assert pacer.delay_s(10**9) == 0.0 and pacer.missed_deadlines == 0


def test_speed_change_reanchors_without_a_jump() -> None:
    clock = FakeClock()
    pacer = Pacer(1.0, now=clock)
    clock.t += 1.0
    pacer.set_speed(10.0, 1_000_000)
    assert pacer.delay_s(2_000_000) == pytest.approx(0.1)


@pytest.mark.parametrize(("text", "speed"), [("max", None), ("MAX", None), ("1", 1.0), ("2.5", 2.5)])
def test_parse_speed(text: str, speed: float | None) -> None:
    assert parse_speed(text) == speed


@pytest.mark.parametrize("text", ["0", "-1", "nan", "inf", "fast"])
def test_parse_speed_refuses_nonsense(text: str) -> None:
    with pytest.raises(ValueError):
        parse_speed(text)
