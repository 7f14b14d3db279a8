"""Block-drawn random streams: one seeded ``numpy.random.Generator`` per noise source.

Drawing normals one by one from a Generator costs ~1 µs a call; drawing 1024 at a time and
handing them out as Python floats costs ~0.1 µs a value. The sequence depends only on the
generator's seed, so runs stay bit-for-bit repeatable.
"""

from __future__ import annotations

import numpy as np

BLOCK = 1024


class _BlockStream:
    """Floats from ``draw(n)`` (a Generator method), drawn ``block`` at a time."""

    __slots__ = ("_draw", "_buf", "_i", "_n")

    def __init__(self, draw, block: int = BLOCK) -> None:
        self._draw = draw
        self._n = block
        self._buf: list[float] = []
        self._i = block

    def next(self) -> float:
        i = self._i
        if i >= self._n:
            self._buf = self._draw(self._n).tolist()
            i = 0
        self._i = i + 1
        return self._buf[i]

    def take(self, n: int) -> tuple[list[float], int]:
        """Reserve ``n`` values: returns the buffer and the index of the first (n ≤ block)."""
        i = self._i
        if i + n > self._n:
            self._buf = self._draw(self._n).tolist()
            i = 0
        self._i = i + n
        return self._buf, i

    def next3(self) -> tuple[float, float, float]:
        i = self._i
        if i + 3 > self._n:
            self._buf = self._draw(self._n).tolist()
            i = 0
        self._i = i + 3
        b = self._buf
        return b[i], b[i + 1], b[i + 2]


class NormalStream(_BlockStream):
    """Standard normal floats from ``rng``, drawn in blocks."""

    __slots__ = ()

    def __init__(self, rng: np.random.Generator, block: int = BLOCK) -> None:
        super().__init__(rng.standard_normal, block)


class UniformStream(_BlockStream):
    """Uniform [0, 1) floats from ``rng``, drawn in blocks."""

    __slots__ = ()

    def __init__(self, rng: np.random.Generator, block: int = BLOCK) -> None:
        super().__init__(rng.random, block)
