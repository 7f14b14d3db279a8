"""The fixed-rate scheduler: exact integer-µs rates, order, and validation."""

from __future__ import annotations

import pytest

from quadsitl.runtime.scheduler import Scheduler, period_us_from_hz


def test_tasks_run_at_their_rates_in_order_added() -> None:
    sched = Scheduler()
    calls: list[tuple[str, int]] = []
    for name, hz in (("physics", 1000), ("controller", 500), ("estimator", 250), ("gps", 50)):
        period = period_us_from_hz(hz)
        sched.add(name, period, lambda t, n=name: calls.append((n, t)))
    assert sched.tick_us == 1000
    for t in range(0, 1_000_000, sched.tick_us):  # one simulated second
        sched.run(t)
    counts = {n: sum(1 for c in calls if c[0] == n) for n in ("physics", "controller", "estimator", "gps")}
    assert counts == {"physics": 1000, "controller": 500, "estimator": 250, "gps": 50}
    at_zero = [n for n, t in calls if t == 0]
    assert at_zero == ["physics", "controller", "estimator", "gps"]


def test_offset_shifts_a_task_within_its_period() -> None:
    sched = Scheduler()
    seen: list[int] = []
    sched.add("base", 1000, lambda t: None)
    sched.add("late", 4000, seen.append, offset_us=1000)
    for t in range(0, 12_000, 1000):
        sched.run(t)
    assert seen == [1000, 5000, 9000]


@pytest.mark.parametrize("hz", [0.0, -5.0, 3.0])
def test_rates_must_be_positive_whole_microsecond_periods(hz: float) -> None:
    with pytest.raises(ValueError):
        period_us_from_hz(hz)


def test_bad_offset_refused() -> None:
    with pytest.raises(ValueError, match="offset"):
        Scheduler().add("x", 1000, lambda t: None, offset_us=1000)


def test_table_and_modulo_paths_agree(monkeypatch) -> None:
    import quadsitl.runtime.scheduler as mod

    def trace(max_ticks: int) -> list[tuple[str, int]]:
        monkeypatch.setattr(mod, "MAX_TABLE_TICKS", max_ticks)
        sched = Scheduler()
        calls: list[tuple[str, int]] = []
        for name, period, offset in (("a", 1000, 0), ("b", 3000, 1000), ("c", 7000, 0), ("d", 20000, 5000)):
            sched.add(name, period, lambda t, n=name: calls.append((n, t)), offset_us=offset)
        for t in range(0, 300_000, 1000):
            sched.run(t)
        return calls

    fast, slow = trace(100_000), trace(1)
    assert fast == slow and len(fast) > 300
