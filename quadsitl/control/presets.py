"""Named starting points of a controller profile: ``preset: NAME`` in ``controller_profile``.

Each controller package keeps its own table (``control.gpi.PRESETS``, ``control.tfl.PRESETS``);
this is the one rule for applying one: the preset's keys first, then the profile's other keys
over them, a nested mapping (one axis's poles, say) merged key by key rather than replaced.
"""

from __future__ import annotations

from collections.abc import Mapping

from qsconfig import SchemaError


def with_preset(cfg: Mapping[str, object], presets: Mapping[str, Mapping[str, object]]) -> Mapping[str, object]:
    """``cfg`` with its ``preset`` (if any) expanded; an unknown name is a SchemaError."""
    if "preset" not in cfg:
        return cfg
    name = cfg["preset"]
    if not isinstance(name, str) or name not in presets:
        raise SchemaError("controller_profile.preset",
                          f"must be one of {', '.join(map(repr, presets))}, got {name!r}")
    out: dict[str, object] = {k: (dict(v) if isinstance(v, Mapping) else v) for k, v in presets[name].items()}
    for key, value in cfg.items():
        if key == "preset":
            continue
        base = out.get(key)
        out[key] = {**base, **value} if isinstance(base, Mapping) and isinstance(value, Mapping) else value
    return out
