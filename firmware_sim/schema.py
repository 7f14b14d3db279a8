"""Typed, validated dataclasses from YAML mappings, with errors that name the key path.

One copy for the whole project (vehicle profiles, controller profiles, scenarios): the
simulator owns it because it imports nothing of ours, and ``quadsitl`` and ``mission`` may
import this leaf.

Supported field types: ``float``, ``int``, ``bool``, ``str``, enums (by value), nested
frozen dataclasses, ``tuple[T, ...]`` / fixed ``tuple[A, B, C]``, ``X | None``. Unknown keys
are refused, missing keys take the dataclass default, and every float must be finite.
Range checks go in a ``__post_init__`` that raises ``ValueError``; the message is reported
with the key path of the object.
"""

from __future__ import annotations

import dataclasses
import enum
import math
import types
import typing
from collections.abc import Mapping
from pathlib import Path
from typing import Any, TypeVar, cast

import yaml

T = TypeVar("T")


class SchemaError(ValueError):
    """A value in a configuration file is wrong; ``key_path`` says where."""

    def __init__(self, key_path: str, reason: str, source: str | None = None) -> None:
        self.key_path = key_path or "<root>"
        self.reason = reason
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{self.key_path}: {reason}")


def _join(path: str, key: str | int) -> str:
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


def _convert(tp: Any, value: Any, path: str) -> Any:
    origin = typing.get_origin(tp)
    if tp is Any:
        return value
    if origin in (typing.Union, types.UnionType):
        args = typing.get_args(tp)
        if value is None:
            if type(None) in args:
                return None
            raise SchemaError(path, "must not be null")
        non_none = [a for a in args if a is not type(None)]
        if len(non_none) == 1:  # ``X | None``: X's own error, with its full key path
            return _convert(non_none[0], value, path)
        errors = []
        for arg in args:
            if arg is type(None):
                continue
            try:
                return _convert(arg, value, path)
            except SchemaError as exc:
                errors.append(exc.reason)
        raise SchemaError(path, " or ".join(errors))
    if origin is tuple:
        args = typing.get_args(tp)
        if not isinstance(value, (list, tuple)):
            raise SchemaError(path, f"must be a list, got {type(value).__name__}")
        if len(args) == 2 and args[1] is Ellipsis:
            return tuple(_convert(args[0], v, _join(path, i)) for i, v in enumerate(value))
        if len(value) != len(args):
            raise SchemaError(path, f"must have {len(args)} elements, got {len(value)}")
        return tuple(_convert(a, v, _join(path, i)) for i, (a, v) in enumerate(zip(args, value)))
    if origin in (dict, Mapping) or tp is dict:
        if not isinstance(value, Mapping):
            raise SchemaError(path, "must be a mapping")
        return dict(value)
    if isinstance(tp, type) and dataclasses.is_dataclass(tp):
        return from_mapping(tp, value, path)
    if isinstance(tp, type) and issubclass(tp, enum.Enum):
        try:
            return tp(value)
        except ValueError:
            allowed = ", ".join(repr(m.value) for m in tp)
            raise SchemaError(path, f"must be one of {allowed}, got {value!r}") from None
    if tp is bool:
        if not isinstance(value, bool):
            raise SchemaError(path, f"must be true or false, got {value!r}")
        return value
    if tp is int:
        if isinstance(value, bool) or not isinstance(value, int):
            raise SchemaError(path, f"must be an integer, got {value!r}")
        return value
    if tp is float:
        if isinstance(value, bool) or not isinstance(value, (int, float)):
            raise SchemaError(path, f"must be a number, got {value!r}")
        f = float(value)
        if not math.isfinite(f):
            raise SchemaError(path, f"must be finite, got {value!r}")
        return f
    if tp is str:
        if not isinstance(value, str):
            raise SchemaError(path, f"must be a string, got {value!r}")
        return value
    raise TypeError(f"schema: unsupported field type {tp!r} at {path}")


def from_mapping(cls: type[T], data: Any, path: str = "") -> T:
    """Build dataclass ``cls`` from a mapping, validating types; errors name the key path."""
    if not isinstance(data, Mapping):
        raise SchemaError(path, f"must be a mapping, got {type(data).__name__}")
    hints = typing.get_type_hints(cls)
    fields = {f.name: f for f in dataclasses.fields(cast(Any, cls)) if f.init}  # cls: a dataclass
    unknown = sorted(set(data) - set(fields))
    if unknown:
        raise SchemaError(_join(path, str(unknown[0])), f"unknown key (allowed: {', '.join(fields)})")
    kwargs = {}
    for name, f in fields.items():
        if name in data:
            kwargs[name] = _convert(hints[name], data[name], _join(path, name))
        elif f.default is dataclasses.MISSING and f.default_factory is dataclasses.MISSING:
            raise SchemaError(_join(path, name), "is required")
    try:
        return cls(**kwargs)
    except ValueError as exc:
        if isinstance(exc, SchemaError):
            raise
        raise SchemaError(path, str(exc)) from None


def load_yaml(path: str | Path) -> Any:
    """``yaml.safe_load`` a file, turning syntax errors into a SchemaError with the line."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise SchemaError("", f"cannot read file: {exc.strerror}", source=str(p)) from None
    try:
        return yaml.safe_load(text)
    except yaml.YAMLError as exc:
        mark = getattr(exc, "problem_mark", None)
        where = f"line {mark.line + 1}, column {mark.column + 1}" if mark else "?"
        problem = getattr(exc, "problem", None) or str(exc)
        raise SchemaError(where, f"YAML syntax error: {problem}", source=str(p)) from None


def load_file(cls: type[T], path: str | Path, key: str | None = None) -> T:
    """Load a YAML file (optionally one top-level ``key`` of it) into dataclass ``cls``."""
    data = load_yaml(path)
    root = ""
    if key is not None:
        if not isinstance(data, Mapping) or key not in data:
            raise SchemaError(key, "is required", source=str(path))
        data, root = data[key], key
    try:
        return from_mapping(cls, data, root)
    except SchemaError as exc:
        raise SchemaError(exc.key_path, exc.reason, source=str(path)) from None
