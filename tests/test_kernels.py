"""quadsitl.kernels: a kernel compiles once, at set-up, equals its Python reference, and the
Python kernel flies when compiling is switched off."""

from __future__ import annotations

import math

from quadsitl import kernels


def _norm_and_angle(x: float, y: float, z: float) -> tuple[float, float]:
    n = math.sqrt(x * x + y * y + z * z)
    return n, math.atan2(y, x)


def test_compiled_equals_the_python_kernel_and_is_compiled_once() -> None:
    k = kernels.compiled(_norm_and_angle, 1.0, 2.0, 3.0)
    assert kernels.jit_enabled()
    assert k is not _norm_and_angle  # numba is a declared dependency: CI compiles
    for args in ((0.3, -1.7, 2.2), (1e-9, 4.0, -3.0), (-2.0, -0.0, 0.5)):
        assert k(*args) == _norm_and_angle(*args)  # same arithmetic, same bits
    assert kernels.compiled(_norm_and_angle) is k


def test_switched_off_returns_the_python_kernel(monkeypatch) -> None:
    monkeypatch.setenv("QUADSITL_JIT", "0")
    assert not kernels.jit_enabled()
    assert kernels.compiled(_norm_and_angle, 1.0, 2.0, 3.0) is _norm_and_angle
