"""Positional builders for the frozen, slotted message dataclasses built on the per-tick path.

A frozen dataclass's ``__init__`` sets each field by name through ``object.__setattr__``,
which costs more than most per-tick arithmetic (2.8 µs for a ``FlatReference``, measured
here). ``positional_builder(cls)`` returns ``build(*fields)`` taking every field in
declaration order, which makes the same object (``==``, same type, same slots) by writing
its slots directly: for classes with no ``__post_init__`` (nothing to check or derive).
"""

from __future__ import annotations

import dataclasses
from collections.abc import Callable
from typing import Any, TypeVar

T = TypeVar("T")


def positional_builder(cls: type[T]) -> Callable[..., T]:
    """``build(f0, f1, …)`` for ``cls``'s fields in order; no defaults, no checks."""
    params = getattr(cls, "__dataclass_params__", None)
    if params is None or not params.frozen or "__slots__" not in cls.__dict__:
        raise TypeError(f"{cls.__name__}: not a frozen, slotted dataclass")
    if hasattr(cls, "__post_init__"):
        raise TypeError(f"{cls.__name__} has a __post_init__: build it through its __init__")
    names = [f.name for f in dataclasses.fields(cls)]  # type: ignore[arg-type]
    scope: dict[str, Any] = {"_new": object.__new__, "_cls": cls}
    body = []
    for i, name in enumerate(names):
        scope[f"_set{i}"] = getattr(cls, name).__set__  # the slot's own descriptor
        body.append(f"    _set{i}(o, {name})\n")
    src = f"def build({', '.join(names)}):\n    o = _new(_cls)\n{''.join(body)}    return o\n"
    exec(compile(src, f"<positional_builder {cls.__name__}>", "exec"), scope)  # noqa: S102 - our own text
    build = scope["build"]
    build.__doc__ = f"{cls.__name__}({', '.join(names)}), positionally (qsconfig.positional)."
    return build
