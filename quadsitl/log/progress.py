"""A progress bar for long ``quadsitl fly`` runs: on a terminal only, silent when piped.

Used as an observer (``es.add_observer(period_us, bar)``): each call compares simulated time
with the run's end and redraws at most every ``min_interval_s`` of wall time, on stderr, so
the JSON on stdout stays clean. When stderr is not a terminal, every call returns at once.
"""

from __future__ import annotations

import sys
from typing import Any, TextIO

from quadsitl.runtime.clock import monotonic_s


class ProgressBar:
    def __init__(
        self,
        total_s: float,
        *,
        stream: TextIO | None = None,
        width: int = 30,
        min_interval_s: float = 0.2,
        enabled: bool | None = None,
        label: str = "fly",
    ) -> None:
        self.stream = stream if stream is not None else sys.stderr
        isatty = getattr(self.stream, "isatty", None)
        self.enabled = bool(isatty and isatty()) if enabled is None else enabled
        self.total_s = max(float(total_s), 1e-9)
        self.width = width
        self.min_interval_s = min_interval_s
        self.label = label
        self._start = monotonic_s()
        self._last_draw = -1e9
        self._drawn = False

    def __call__(self, es: Any) -> None:
        if self.enabled:
            self.update(es.t_us * 1e-6)

    def update(self, t_s: float, *, force: bool = False) -> None:
        if not self.enabled:
            return
        now = monotonic_s()
        if not force and now - self._last_draw < self.min_interval_s:
            return
        self._last_draw = now
        self.stream.write("\r" + self.render(t_s, now - self._start))
        self.stream.flush()
        self._drawn = True

    def render(self, t_s: float, wall_s: float) -> str:
        frac = min(max(t_s / self.total_s, 0.0), 1.0)
        full = int(round(frac * self.width))
        rtf = t_s / wall_s if wall_s > 0 else 0.0
        eta = (self.total_s - t_s) / rtf if rtf > 0 else float("inf")
        eta_txt = f"{eta:5.0f} s left" if eta != float("inf") else "   ?  s left"
        return (
            f"{self.label} [{'#' * full}{'.' * (self.width - full)}] {100 * frac:5.1f}% "
            f"t={t_s:7.1f}/{self.total_s:.1f} s  ×{rtf:5.1f} real time  {eta_txt}"
        )

    def close(self, t_s: float | None = None) -> None:
        """Draw the final state and end the line (nothing if never drawn or disabled)."""
        if not self.enabled:
            return
        if t_s is not None:
            self.update(t_s, force=True)
        if self._drawn:
            self.stream.write("\n")
            self.stream.flush()
