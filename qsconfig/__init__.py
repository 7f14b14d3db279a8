"""Configuration files → typed, validated frozen dataclasses, on pydantic; errors name the file
and the key path.

The one copy for every package (vehicle profiles in ``firmware_sim``, references in
``mission``, scenarios, worlds and controller profiles in ``quadsitl``): a leaf that imports
nothing of ours, so each package validates its own configuration without importing another.

The dataclasses stay plain ``dataclasses`` (the per-tick code reads their floats); pydantic
builds one validator per class from their type hints, once. On top of pydantic's lax mode the
validator is tightened to what a YAML file should mean: numbers, booleans and strings are not
coerced into one another (``"1.5"`` and ``true`` are not numbers, ``1`` is not ``true``; an
integer is a float), every float must be finite, and unknown keys are refused. Lists become
tuples. Range checks go in a ``__post_init__`` that raises ``ValueError``; the message is
reported with the key path of the object.
"""

from __future__ import annotations

import dataclasses
import functools
import types
import typing
from collections.abc import Hashable, Mapping
from pathlib import Path
from typing import Any, TypeVar

import pydantic
import pydantic_core
import yaml

T = TypeVar("T")
_SCALARS = ("int", "float", "bool", "str")


class SchemaError(ValueError):
    """A value in a configuration file is wrong; ``key_path`` says where, ``source`` in which file."""

    def __init__(self, key_path: str, reason: str, source: str | None = None) -> None:
        self.key_path = key_path or "<root>"
        self.reason = reason
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{self.key_path}: {reason}")


def join_key(path: str, key: str | int) -> str:
    """``path`` extended by a mapping key (``a.b``) or a list index (``a[3]``)."""
    if isinstance(key, int):
        return f"{path}[{key}]"
    return f"{path}.{key}" if path else key


_KINDS = {"int": "an integer", "float": "a number", "bool": "true or false", "str": "a string",
          "dict": "a mapping", "dataclass": "a mapping", "tuple": "a list", "list": "a list",
          "enum": "one of its names", "none": "null", "any": "anything"}


def _tighten(node: Any) -> None:
    """Walk a pydantic core schema: strict scalars, finite floats, no unknown keys, and one
    error for a union (not one per member, under member tags that are not keys)."""
    if isinstance(node, dict):
        kind = node.get("type")
        if kind in _SCALARS:
            node["strict"] = True
        if kind == "float":
            node["allow_inf_nan"] = False
        elif kind == "dataclass-args":
            node["extra_behavior"] = "forbid"
        elif kind == "union":
            kinds = [_KINDS.get(c.get("type", ""), "a value") if isinstance(c, dict) else "a value"
                     for c in node["choices"]]
            node["custom_error_type"] = "union_type"
            node["custom_error_message"] = "must be " + " or ".join(dict.fromkeys(kinds))
        for v in node.values():
            _tighten(v)
    elif isinstance(node, list | tuple):
        for v in node:
            _tighten(v)


@functools.cache
def _validator(cls: Hashable) -> pydantic_core.SchemaValidator:
    schema = pydantic.TypeAdapter(typing.cast(Any, cls)).core_schema
    _tighten(schema)
    return pydantic_core.SchemaValidator(schema)


def _field_type(tp: Any, key: str | int) -> Any:
    """The type one key (or index) below ``tp``, through ``X | None`` and tuples."""
    args = [a for a in typing.get_args(tp) if a is not type(None)]
    if typing.get_origin(tp) in (typing.Union, types.UnionType) and len(args) == 1:
        tp, args = args[0], list(typing.get_args(args[0]))
    if isinstance(key, int):
        if typing.get_origin(tp) is tuple and args:
            return args[0] if len(args) == 2 and args[1] is Ellipsis else args[min(key, len(args) - 1)]
        return Any
    if dataclasses.is_dataclass(tp):
        return typing.get_type_hints(tp).get(key, Any)
    return Any


def _init_fields(tp: Any) -> list[str]:
    if not (isinstance(tp, type) and dataclasses.is_dataclass(tp)):
        return []
    return [f.name for f in dataclasses.fields(tp) if f.init]


def _got(value: Any) -> str:
    return f", got {value!r}" if not isinstance(value, Mapping | list | tuple) else f", got {type(value).__name__}"


def _reason(cls: type, err: Any) -> tuple[tuple[str | int, ...], str]:
    """(loc, reason) of pydantic's first error, in this project's words."""
    loc, kind, value = tuple(err["loc"]), err["type"], err.get("input")
    ctx = err.get("ctx") or {}
    if kind == "unexpected_keyword_argument":
        owner: Any = cls
        for k in loc[:-1]:
            owner = _field_type(owner, k)
        return loc, f"unknown key (allowed: {', '.join(_init_fields(owner))})"
    if kind == "missing" and loc and isinstance(loc[-1], int):  # a fixed-length tuple too short
        owner = cls
        for k in loc[:-1]:
            owner = _field_type(owner, k)
        n = len([a for a in typing.get_args(owner) if a is not Ellipsis])
        return loc[:-1], f"must have {n} elements, got {len(value) if hasattr(value, '__len__') else '?'}"
    if kind == "too_long":
        return loc, f"must have {ctx.get('max_length')} elements, got {ctx.get('actual_length')}"
    if kind == "missing":
        return loc, "is required"
    if kind == "value_error":
        return loc, str(ctx.get("error", err["msg"]))
    if kind == "finite_number":
        return loc, f"must be finite, got {value!r}"
    if kind == "enum":
        return loc, f"must be one of {ctx.get('expected')}, got {value!r}"
    words = {"bool_type": "must be true or false", "int_type": "must be an integer",
             "int_from_float": "must be an integer", "float_type": "must be a number",
             "string_type": "must be a string", "dict_type": "must be a mapping",
             "dataclass_type": "must be a mapping", "tuple_type": "must be a list",
             "list_type": "must be a list", "union_type": err["msg"]}
    if kind in words:
        return loc, words[kind] + _got(value)
    return loc, err["msg"]


def from_mapping(cls: type[T], data: Any, path: str = "") -> T:
    """Build dataclass ``cls`` from a mapping, validating types; errors name the key path."""
    if not isinstance(data, Mapping):
        raise SchemaError(path, f"must be a mapping, got {type(data).__name__}")
    try:
        return typing.cast(T, _validator(typing.cast(Hashable, cls)).validate_python(data if isinstance(data, dict) else dict(data)))
    except pydantic_core.ValidationError as exc:
        # pydantic reports every error, inner ones first; say the outermost on the first one's
        # branch (a list of the wrong length before its elements)
        found = [(*_reason(cls, e), e) for e in exc.errors()]
        first = found[0][0]
        loc, reason, err = min((f for f in found if f[0] == first[:len(f[0])]), key=lambda f: len(f[0]))
        inner = (err.get("ctx") or {}).get("error")
        key = path
        for k in loc:
            key = join_key(key, k)
        if isinstance(inner, SchemaError):  # raised by a nested loader in a __post_init__
            sub = "" if inner.key_path == "<root>" else inner.key_path
            raise SchemaError(join_key(key, sub) if sub else key, inner.reason, inner.source) from None
        raise SchemaError(key, reason) from None


def load_yaml(path: str | Path) -> Any:
    """``yaml.safe_load`` a file, turning syntax errors into a SchemaError with the line."""
    p = Path(path)
    try:
        text = p.read_text()
    except OSError as exc:
        raise SchemaError("", f"cannot read file: {exc.strerror}", source=str(p)) from None
    except UnicodeDecodeError as exc:
        raise SchemaError("", f"not UTF-8 text (byte {exc.start})", source=str(p)) from None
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
