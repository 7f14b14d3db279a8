"""Compiled forms of the stack's per-tick kernels: one place for how a kernel is compiled.

A kernel is a plain-Python function of floats and tuples (the readable reference, tested
and kept); :func:`compiled` returns the same function compiled by numba, or the function
itself when compiling is switched off (``QUADSITL_JIT=0``) or numba is missing. The compiled
form is checked against the Python one by the kernel's own tests (bit-for-bit, or to a stated
ulp bound).

Compilation happens when :func:`compiled` is called, at set-up: the caller passes one example
call (``warm``) that fixes the signature, so no flight pays the compile. numba's on-disk cache
(``cache=True``, in the module's ``__pycache__``, or numba's user cache where that is not
writable) makes later processes load instead of compile.
"""

from __future__ import annotations

import os
from collections.abc import Callable
from typing import Any, TypeVar

try:  # a declared dependency; the Python kernels fly without it
    import numba
except ImportError:  # pragma: no cover
    numba = None  # type: ignore[assignment]

F = TypeVar("F", bound=Callable[..., Any])

# Compiled kernels by function: one compilation per kernel and process.
_COMPILED: dict[Callable[..., Any], Callable[..., Any]] = {}
# Plain-Python functions compiled kernels may call (``callable_from_kernels``).
_CALLABLE: set[Callable[..., Any]] = set()


def jit_enabled() -> bool:
    """``False`` when numba is absent or ``QUADSITL_JIT=0`` asks for the Python kernels."""
    return numba is not None and os.environ.get("QUADSITL_JIT", "1") != "0"


def compiled(fn: F, *warm: Any, one_signature: bool = False) -> F:
    """``fn`` compiled (once per process, cached on disk), called once with ``warm`` so that
    its signature is compiled now; ``fn`` itself when :func:`jit_enabled` is false.

    ``one_signature``: the warm call's signature is the kernel's only one; a later call
    converts its arguments to it (an int where the warm call had a float) instead of
    compiling another specialisation in flight, which would stall the loop for seconds."""
    if not jit_enabled():
        return fn
    kernel = _COMPILED.get(fn)
    if kernel is None:
        kernel = numba.njit(cache=True)(fn)
        if warm:
            kernel(*warm)
        if one_signature:
            kernel.disable_compile()
        _COMPILED[fn] = kernel
    return kernel  # type: ignore[return-value]


def callable_from_kernels(*fns: Callable[..., Any]) -> None:
    """Let compiled kernels call these plain-Python functions (numba's ``register_jitable``):
    the helpers of a kernel whose package may not import numba (``mission``), or that stay
    callable from Python as they are. No effect when :func:`jit_enabled` is false."""
    if not jit_enabled():
        return
    from numba.extending import register_jitable

    for fn in fns:
        if fn not in _CALLABLE:
            register_jitable(fn)
            _CALLABLE.add(fn)
