"""Campaign files: many ``quadsitl fly`` flights over an envelope, compared across controllers.

A campaign file (YAML) names a base scenario, the scenario fields to vary and how, the
controllers to compare, and how many samples to draw; ``quadsitl campaign FILE`` flies them
all. Every flight is a plain scenario (what ``quadsitl fly`` accepts) plus a controller and a
seed, so any row can be re-flown alone (``quadsitl campaign replay``).

```yaml
name: small                       # default: the file's stem
sampler_seed: 1                   # the file and this seed fix every row (see below)
n_samples: 8                      # random draws (per grid point, per part)
controllers: [pid, gpi]           # each sample is flown by each, same seed (same noise);
                                  #   the first is the reference of the paired comparison
controller_profiles:              # optional: the profile each controller flies with
  gpi: {preset: gps}              #   (a mapping, or a file relative to this one); a controller
                                  #   not listed flies the base's profile if it is the base's
                                  #   controller, else its defaults (as `fly --controller` does)
base: ../gpi-helix.yaml           # a scenario file (relative to this one), or a scenario mapping
dimensions:                       # scenario key path → how it varies, applied in this order
  seed: {int: [0, 1000000]}       #   default: a seed drawn per sample
  model_error.mass_scale: {uniform: [0.95, 1.05]}
  model_error.inertia_scale: {normal: [1.0, 0.05], clip: [0.85, 1.15]}
  vehicle_overrides.rotors.time_constant_s: {log_uniform: [0.015, 0.05]}
  vehicle_overrides.sensors.position_source: [mocap, gps]      # a list: one value drawn
  vehicle_overrides.sensors.gps.pos_noise_std_m: {times: {log_uniform: [0.5, 2]}}
  wind.steady_ned_m_s: {generate: vector, horizontal: [0, 6], vertical: [-0.5, 0.5]}
  wind.dryden.intensity_m_s: {uniform: [0, 1]}
  faults[0].fraction: {uniform: [0, 0.15]}     # indexes an element the base already has
  metrics_after_s: {grid: [2, 5]}              # every sample at every grid value
  reference: {generate: trajectory, families: [circle, figure8]}
parts:                            # optional sub-campaigns: each may override base,
  - name: trajectories            #   controllers, controller_profiles, n_samples; its
    controllers: [pid, gpi]       #   dimensions are added after the top-level ones
    dimensions: {reference: {generate: trajectory}}
  - name: paths
    controllers: [pid, tfl]
    dimensions: {reference: {generate: path}}
map: [wind.steady_ned_m_s.horizontal_m_s, reference.tilt_deg]   # axes of the crash/error map
```

Key paths: ``a.b.c`` walks (and creates) mappings; ``[i]`` indexes a list the base already
holds; under ``vehicle_overrides`` a mapping for a list applies to every element (as in the
scenario format), and the profile's own values are the base that ``times`` scales.

Distributions: a list (one element, uniformly); ``{uniform: [lo, hi]}``; ``{normal: [mean,
sd]}`` with an optional ``clip: [lo, hi]``; ``{log_uniform: [lo, hi]}`` (lo > 0); ``{int:
[lo, hi]}`` (inclusive); ``{times: DIST}`` (the base value times a draw); ``{grid: [...]}``
(the cartesian product over all grid dimensions, the same random draws at each grid point,
so a grid isolates its own effect); ``{value: X}`` or a plain scalar (a constant);
``{generate: NAME, ...}`` (``quadsitl.campaign.generators``: ``vector``, ``dropout``,
``trajectory``, ``path``; the envelope families of ENVELOPE.md).

Determinism: the draw of dimension ``key`` for random sample ``r`` of part ``p`` comes from
its own generator, seeded by ``SeedSequence(sampler_seed, spawn_key=(p, r, crc32(key)))``;
every sample is drawn up front, in the parent, so rows do not depend on the backend, the
number of workers or their scheduling; adding a dimension does not change the others.

Columns of the results (``quadsitl.campaign.results``): ``row``, ``part``, ``sample``,
``controller``, ``seed``, one column per dimension (generators record several, e.g.
``reference.family``), the metrics of ``quadsitl fly``, ``status`` (ok / crashed / error),
``crash_reason``, ``wall_s``, and ``scenario_yaml``: the scenario flown, in full.

Errors (``CampaignError``) name the campaign key (``dimensions.wind.steddy: ...``) and are
raised before any flight: every sample is validated as a scenario up front.
"""

from __future__ import annotations

import copy
import dataclasses
import hashlib
import math
import re
import zlib
from collections.abc import Mapping, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from firmware_sim.profile import BUILTIN_PROFILES
from qsconfig import SchemaError, load_yaml


class CampaignError(ValueError):
    """A campaign file is wrong; the message names the file and the campaign key."""

    def __init__(self, key: str, reason: str, source: str | None = None) -> None:
        self.key = key
        self.reason = reason
        self.source = source
        where = f"{source}: " if source else ""
        super().__init__(f"{where}{key}: {reason}")


# --------------------------------------------------------------------------- key paths

KeyPath = tuple[str | int, ...]
_TOKEN = re.compile(r"(?:^|\.)([^.\[\]]+)|\[(\d+)\]")


def parse_key_path(key: str) -> KeyPath:
    """``"wind.gusts[0].peak_ned_m_s"`` → ``("wind", "gusts", 0, "peak_ned_m_s")``."""
    if not isinstance(key, str) or not key:
        raise ValueError("a key path must be a non-empty string")
    out: list[str | int] = []
    pos = 0
    while pos < len(key):
        m = _TOKEN.match(key, pos)
        if m is None:
            raise ValueError(f"cannot read the key path {key!r} at character {pos}")
        out.append(m.group(1) if m.group(1) is not None else int(m.group(2)))
        pos = m.end()
    if not isinstance(out[0], str):
        raise ValueError("a key path starts with a key, not an index")
    return tuple(out)


_MISSING = object()


def get_path(tree: Any, path: KeyPath) -> Any:
    """The value at ``path`` or ``_MISSING``; a key on a list reads its first element."""
    node = tree
    for part in path:
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                return _MISSING
            node = node[part]
        else:
            if isinstance(node, list) and node:
                node = node[0]
            if not isinstance(node, Mapping) or part not in node:
                return _MISSING
            node = node[part]
    return node


def set_path(tree: dict, path: KeyPath, value: Any, where: str) -> None:
    """Set ``value`` at ``path`` in ``tree`` (in place), creating mappings on the way."""
    node: Any = tree
    for i, part in enumerate(path):
        last = i == len(path) - 1
        if isinstance(part, int):
            if not isinstance(node, list) or part >= len(node):
                raise CampaignError(where, f"index [{part}] is not in the base scenario (give the list there)")
            if last:
                node[part] = value
            else:
                node = node[part]
            continue
        if not isinstance(node, dict):
            raise CampaignError(where, f"{part!r} is under a value that is not a mapping")
        if last:
            node[part] = value
        else:
            nxt = node.get(part)
            if nxt is None:
                nxt = node[part] = {}
            node = nxt


# --------------------------------------------------------------------------- distributions


def _is_number(v: Any) -> bool:
    return isinstance(v, (int, float)) and not isinstance(v, bool)


def _pair(v: Any, where: str, *, what: str = "[lo, hi]") -> tuple[float, float]:
    if (not isinstance(v, (list, tuple)) or len(v) != 2 or not all(_is_number(x) for x in v)
            or not all(math.isfinite(x) for x in v)):
        raise CampaignError(where, f"must be {what} (two finite numbers), got {v!r}")
    return float(v[0]), float(v[1])


@dataclass(frozen=True, slots=True)
class Draw:
    """A random scalar: ``kind`` in uniform, normal, log_uniform, int, choice, value."""

    kind: str
    args: tuple
    clip: tuple[float, float] | None = None

    @property
    def numeric(self) -> bool:
        return self.kind in ("uniform", "normal", "log_uniform", "int")

    def __call__(self, rng: np.random.Generator) -> Any:
        a = self.args
        if self.kind == "uniform":
            x = float(rng.uniform(a[0], a[1]))
        elif self.kind == "normal":
            x = float(rng.normal(a[0], a[1]))
        elif self.kind == "log_uniform":
            x = float(math.exp(rng.uniform(math.log(a[0]), math.log(a[1]))))
        elif self.kind == "int":
            return int(rng.integers(a[0], a[1], endpoint=True))
        elif self.kind == "choice":
            return copy.deepcopy(a[int(rng.integers(len(a)))])
        else:
            return copy.deepcopy(a[0])
        if self.clip is not None:
            x = min(max(x, self.clip[0]), self.clip[1])
        return x


def parse_draw(spec: Any, where: str) -> Draw:
    """A list, a scalar, or a one-distribution mapping (see the module docstring)."""
    if isinstance(spec, list):
        if not spec:
            raise CampaignError(where, "an empty list has nothing to draw from")
        return Draw("choice", tuple(spec))
    if not isinstance(spec, Mapping):
        return Draw("value", (spec,))
    kinds = [k for k in ("uniform", "normal", "log_uniform", "int", "value") if k in spec]
    extra = sorted(set(spec) - set(kinds) - {"clip"})
    if len(kinds) != 1 or extra:
        raise CampaignError(where, "must be a list, a number, or one of {uniform, normal, log_uniform, "
                                   "int, times, grid, value, generate: ...}" + (f"; unknown key {extra[0]!r}" if extra else ""))
    kind = kinds[0]
    if kind == "value":
        return Draw("value", (spec["value"],))
    lo, hi = _pair(spec[kind], f"{where}.{kind}", what="[mean, sd]" if kind == "normal" else "[lo, hi]")
    if kind != "normal" and lo > hi:
        raise CampaignError(f"{where}.{kind}", f"lo must be ≤ hi, got [{lo}, {hi}]")
    if kind == "normal" and hi < 0:
        raise CampaignError(f"{where}.normal", "sd must be ≥ 0")
    if kind == "log_uniform" and lo <= 0:
        raise CampaignError(f"{where}.log_uniform", "lo must be > 0")
    if kind == "int":
        if lo != int(lo) or hi != int(hi):
            raise CampaignError(f"{where}.int", "bounds must be integers")
        lo, hi = int(lo), int(hi)
    clip = _pair(spec["clip"], f"{where}.clip") if "clip" in spec else None
    if clip is not None and kind not in ("uniform", "normal", "log_uniform"):
        raise CampaignError(f"{where}.clip", "applies to uniform, normal and log_uniform only")
    return Draw(kind, (lo, hi), clip)


# --------------------------------------------------------------------------- the file


@dataclass(frozen=True, slots=True)
class Dimension:
    key: str
    path: KeyPath
    mode: str  # draw | times | grid | generate
    where: str = ""  # its campaign key, for errors: dimensions.KEY or parts[i].dimensions.KEY
    draw: Draw | None = None
    grid: tuple = ()
    generator: str = ""
    params: Mapping[str, Any] | None = None

    def stream(self, sampler_seed: int, part: int, sample: int) -> np.random.Generator:
        tag = zlib.crc32(self.key.encode())
        return np.random.default_rng(np.random.SeedSequence(sampler_seed, spawn_key=(part, sample, tag)))


@dataclass(frozen=True, slots=True)
class Part:
    index: int
    name: str
    base: Mapping[str, Any]  # the base scenario mapping, self-contained (see _base)
    controllers: tuple[str, ...]
    controller_profiles: Mapping[str, Mapping[str, Any]]
    n_samples: int
    dimensions: tuple[Dimension, ...]

    @property
    def grid_dims(self) -> tuple[Dimension, ...]:
        return tuple(d for d in self.dimensions if d.mode == "grid")

    @property
    def n_grid(self) -> int:
        return int(np.prod([len(d.grid) for d in self.grid_dims])) if self.grid_dims else 1


@dataclass(frozen=True, slots=True)
class Campaign:
    name: str
    source: Path
    text_sha256: str
    sampler_seed: int
    parts: tuple[Part, ...]
    map_axes: tuple[str, str] | None


_TOP_KEYS = {"name", "sampler_seed", "n_samples", "controllers", "controller_profiles", "base",
             "dimensions", "parts", "map"}
_PART_KEYS = {"name", "n_samples", "controllers", "controller_profiles", "base", "dimensions"}


def load_campaign(path: str | Path, *, n_samples: int | None = None,
                  parts: Sequence[str] | None = None) -> Campaign:
    """Read and check a campaign file (shape only; ``sampler.draw_samples`` validates scenarios).

    ``parts`` keeps only the named parts. Each part keeps its index in the file, and the
    sampling streams are keyed by that index, so a part's samples are the same whether it is
    flown alone or with the others."""
    p = Path(path)
    src = str(p)
    try:
        data = load_yaml(p)
    except SchemaError as exc:
        raise CampaignError(exc.key_path, exc.reason, source=src) from None
    try:
        camp = _campaign(data, p, n_samples)
        if parts is not None:
            known = [pt.name for pt in camp.parts]
            unknown = [n for n in parts if n not in known]
            if unknown:
                raise CampaignError("parts", f"no part named {unknown[0]!r} (parts: {', '.join(known)})")
            camp = dataclasses.replace(camp, parts=tuple(pt for pt in camp.parts if pt.name in parts))
        return camp
    except CampaignError as exc:
        raise CampaignError(exc.key, exc.reason, source=src) from None


def _campaign(data: Any, p: Path, n_override: int | None) -> Campaign:
    if not isinstance(data, Mapping):
        raise CampaignError("<root>", "a campaign file holds a mapping")
    unknown = sorted(set(data) - _TOP_KEYS)
    if unknown:
        raise CampaignError(unknown[0], f"unknown key (allowed: {', '.join(sorted(_TOP_KEYS))})")
    seed = data.get("sampler_seed", 0)
    if not isinstance(seed, int) or isinstance(seed, bool) or seed < 0:
        raise CampaignError("sampler_seed", f"must be an integer ≥ 0, got {seed!r}")
    parts_spec = data.get("parts") or [{}]
    if not isinstance(parts_spec, list):
        raise CampaignError("parts", "must be a list of sub-campaigns")
    base_dir = p.resolve().parent
    parts = []
    for i, ps in enumerate(parts_spec):
        where = f"parts[{i}]" if data.get("parts") else ""
        if not isinstance(ps, Mapping):
            raise CampaignError(where, "must be a mapping")
        bad = sorted(set(ps) - _PART_KEYS)
        if bad:
            raise CampaignError(f"{where}.{bad[0]}", f"unknown key (allowed: {', '.join(sorted(_PART_KEYS))})")
        parts.append(_part(i, where, data, ps, base_dir, n_override))
    names = [pt.name for pt in parts]
    if len(set(names)) != len(names):
        raise CampaignError("parts", f"part names must differ, got {names}")
    map_axes = data.get("map")
    if map_axes is not None:
        if not isinstance(map_axes, list) or len(map_axes) != 2 or not all(isinstance(a, str) for a in map_axes):
            raise CampaignError("map", "must be two column names [x, y]")
        map_axes = tuple(map_axes)
    return Campaign(name=str(data.get("name") or p.stem), source=p.resolve(),
                    text_sha256=hashlib.sha256(p.read_bytes()).hexdigest(), sampler_seed=seed,
                    parts=tuple(parts), map_axes=map_axes)


def _field(top: Mapping, part: Mapping, key: str, where: str) -> tuple[Any, str]:
    if key in part:
        return part[key], f"{where}.{key}" if where else key
    return top.get(key), key


def _part(index: int, where: str, top: Mapping, ps: Mapping, base_dir: Path,
          n_override: int | None) -> Part:
    ctrls, ck = _field(top, ps, "controllers", where)
    if ctrls is None:
        raise CampaignError(ck, "is required: the controllers to compare, e.g. [pid, gpi]")
    if not isinstance(ctrls, list) or not ctrls:
        raise CampaignError(ck, "must be a non-empty list of controller names")
    from quadsitl.control.registry import CONTROLLER_NAMES

    for j, c in enumerate(ctrls):
        if c not in CONTROLLER_NAMES:
            raise CampaignError(f"{ck}[{j}]", f"unknown controller {c!r} (known: {', '.join(CONTROLLER_NAMES)})")
    if len(set(ctrls)) != len(ctrls):
        raise CampaignError(ck, "lists a controller twice")
    n, nk = _field(top, ps, "n_samples", where)
    n = n_override if n_override is not None else (1 if n is None else n)
    if not isinstance(n, int) or isinstance(n, bool) or n < 1:
        raise CampaignError(nk, f"must be an integer ≥ 1, got {n!r}")
    base_spec, bk = _field(top, ps, "base", where)
    if base_spec is None:
        raise CampaignError(bk, "is required: a scenario file or mapping")
    base = _base(base_spec, bk, base_dir)
    profiles_spec, pk = _field(top, ps, "controller_profiles", where)
    profiles = _profiles(profiles_spec or {}, pk, base_dir)
    dims = []
    for scope, spec in (("", top.get("dimensions")), (where, ps.get("dimensions") if ps is not top else None)):
        if spec is None:
            continue
        dk = f"{scope}.dimensions" if scope else "dimensions"
        if not isinstance(spec, Mapping):
            raise CampaignError(dk, "must be a mapping of scenario key paths")
        dims.extend(_dimension(k, v, f"{dk}.{k}") for k, v in spec.items())
    keys = [d.key for d in dims]
    dup = sorted({k for k in keys if keys.count(k) > 1})
    if dup:
        raise CampaignError(f"{where}.dimensions.{dup[0]}", "is varied twice (top level and part)")
    name = ps.get("name") or (f"part{index}" if top.get("parts") else "all")
    return Part(index=index, name=str(name), base=base, controllers=tuple(ctrls),
                controller_profiles=profiles, n_samples=n, dimensions=tuple(dims))


def _base(spec: Any, where: str, base_dir: Path) -> dict:
    """The base scenario as a mapping that needs no file beside it: the controller profile
    inlined, a profile path made absolute (a builtin profile name stays a name)."""
    if isinstance(spec, str):
        f = (base_dir / spec).resolve()
        try:
            data = load_yaml(f)
        except SchemaError as exc:
            raise CampaignError(where, str(exc)) from None
        sdir = f.parent
    elif isinstance(spec, Mapping):
        data, sdir = spec, base_dir
    else:
        raise CampaignError(where, "must be a scenario file name or a scenario mapping")
    if not isinstance(data, Mapping):
        raise CampaignError(where, "the scenario must be a mapping")
    base = copy.deepcopy(dict(data))
    vehicle = base.get("vehicle", "iris")
    if isinstance(vehicle, str) and vehicle not in BUILTIN_PROFILES:
        base["vehicle"] = str((sdir / vehicle).resolve())
    prof = base.get("controller_profile")
    if isinstance(prof, str):
        base["controller_profile"] = _load_mapping(sdir / prof, f"{where}.controller_profile")
    return base


def _load_mapping(path: Path, where: str) -> dict:
    try:
        data = load_yaml(path)
    except SchemaError as exc:
        raise CampaignError(where, str(exc)) from None
    if not isinstance(data, Mapping):
        raise CampaignError(where, f"{path} must hold a mapping")
    return dict(data)


def _profiles(spec: Any, where: str, base_dir: Path) -> dict:
    if not isinstance(spec, Mapping):
        raise CampaignError(where, "must map controller names to profiles")
    out = {}
    for name, prof in spec.items():
        if isinstance(prof, str):
            out[name] = _load_mapping(base_dir / prof, f"{where}.{name}")
        elif isinstance(prof, Mapping):
            out[name] = dict(prof)
        else:
            raise CampaignError(f"{where}.{name}", "must be a mapping or a file name")
    return out


def _dimension(key: str, spec: Any, where: str) -> Dimension:
    try:
        path = parse_key_path(key)
    except ValueError as exc:
        raise CampaignError(where, str(exc)) from None
    if path[0] in ("controller", "controller_profile"):
        raise CampaignError(where, "controllers are compared with `controllers:` and "
                                   "`controller_profiles:`, not varied as a dimension")
    if isinstance(spec, Mapping) and "generate" in spec:
        from quadsitl.campaign.generators import check_generator

        params = {k: v for k, v in spec.items() if k != "generate"}
        check_generator(spec["generate"], params, where)
        return Dimension(key=key, path=path, mode="generate", where=where, generator=spec["generate"],
                         params=params)
    if isinstance(spec, Mapping) and "grid" in spec:
        grid = spec["grid"]
        if set(spec) != {"grid"} or not isinstance(grid, list) or not grid:
            raise CampaignError(where, "a grid is {grid: [value, ...]} with at least one value")
        return Dimension(key=key, path=path, mode="grid", where=where, grid=tuple(grid))
    if isinstance(spec, Mapping) and "times" in spec:
        if set(spec) != {"times"}:
            raise CampaignError(where, "{times: DIST} takes no other key")
        draw = parse_draw(spec["times"], f"{where}.times")
        if not draw.numeric and not (draw.kind in ("choice", "value") and all(_is_number(x) for x in draw.args)):
            raise CampaignError(f"{where}.times", "must draw numbers")
        return Dimension(key=key, path=path, mode="times", where=where, draw=draw)
    return Dimension(key=key, path=path, mode="draw", where=where, draw=parse_draw(spec, where))
