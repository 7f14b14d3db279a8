"""The pure sampler: a campaign → the deterministic list of flights, each a full scenario.

``flights(campaign)`` draws every sample up front (see ``quadsitl.campaign.spec`` for the
seeding) and returns one ``FlightTask`` per (sample, controller): the scenario mapping that
``quadsitl fly`` would accept, with ``controller``, ``controller_profile`` and ``seed`` set,
so a row is the flight of its ``scenario`` and nothing else. Every scenario is validated with
the loader ``quadsitl fly`` uses before any flight; errors name the campaign key.
"""

from __future__ import annotations

import copy
import itertools
import json
from collections.abc import Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from qsconfig import SchemaError
from quadsitl.campaign.spec import _MISSING, Campaign, CampaignError, Dimension, Part, _is_number, get_path, set_path
from quadsitl.control.registry import DEFAULT_CHOICE

SEED_MAX = 2**31 - 1


@dataclass(frozen=True, slots=True)
class FlightTask:
    row: int
    part: str
    sample: int
    controller: str
    seed: int
    values: Mapping[str, Any]  # the sampled values, by column name
    scenario: Mapping[str, Any]  # what `quadsitl fly` flies
    source: str  # the campaign file: relative names in the scenario resolve beside it


def _column_value(v: Any) -> Any:
    """Scalars as they are; vectors and mappings as JSON text (one column each)."""
    if v is None or isinstance(v, (bool, int, float, str)):
        return v
    return json.dumps(v, sort_keys=True)


def _plain(v: Any) -> Any:
    """numpy scalars and tuples → plain Python, so the scenario dumps to YAML exactly."""
    if isinstance(v, Mapping):
        return {str(k): _plain(x) for k, x in v.items()}
    if isinstance(v, (list, tuple)):
        return [_plain(x) for x in v]
    if hasattr(v, "item") and not isinstance(v, (bool, int, float, str)):
        return v.item()
    return v


def _profile_base(base: Mapping[str, Any], source: Path) -> dict:
    """The vehicle profile's mapping with the base's overrides: what ``times`` scales."""
    from quadsitl.scenario import _load_profile_mapping, deep_merge

    data, _ = _load_profile_mapping(str(base.get("vehicle", "iris")), source.parent)
    return deep_merge(data, base.get("vehicle_overrides") or {})


def _apply(dim: Dimension, scenario: dict, values: dict, value_of: Any, rng: Any,
           profile: Mapping | None) -> None:
    where = dim.where
    if dim.mode == "generate":
        from quadsitl.campaign.generators import generate

        g = generate(dim.generator, dim.params or {}, rng, where)
        set_path(scenario, dim.path, _plain(g.value), where)
        for k, v in g.extra.items():
            scenario[k] = _plain(v)
        for k, v in g.recorded.items():
            values[f"{dim.key}.{k}"] = _column_value(_plain(v))
        return
    if dim.mode == "grid":
        value = copy.deepcopy(value_of)
    else:
        assert dim.draw is not None
        value = dim.draw(rng)
    if dim.mode == "times" or (dim.draw is not None and dim.draw.numeric):
        base_value = _base_value(dim, scenario, profile)
        if base_value is not _MISSING and not _is_number(base_value):
            raise CampaignError(where, f"a {'times' if dim.mode == 'times' else dim.draw.kind} range "
                                       f"needs a number field, but the base has {base_value!r} there")
        if dim.mode == "times":
            if base_value is _MISSING:
                raise CampaignError(where, "times needs a value in the base scenario (or the vehicle profile) to scale")
            value = float(base_value) * float(value)
    value = _plain(value)
    set_path(scenario, dim.path, value, where)
    values[dim.key] = _column_value(value)


def _base_value(dim: Dimension, scenario: Mapping, profile: Mapping | None) -> Any:
    v = get_path(scenario, dim.path)
    if v is _MISSING and dim.path[0] == "vehicle_overrides" and profile is not None:
        v = get_path(profile, dim.path[1:])
    return v


def _grid_points(part: Part) -> list[tuple]:
    return list(itertools.product(*(d.grid for d in part.grid_dims))) or [()]


def sample_part(campaign: Campaign, part: Part) -> list[tuple[int, dict, dict]]:
    """(sample index, sampled values, scenario) for every sample of ``part``, in order."""
    profile = None
    if any(d.mode == "times" or (d.draw is not None and d.draw.numeric)
           for d in part.dimensions if d.path[0] == "vehicle_overrides"):
        profile = _profile_base(part.base, campaign.source)
    out = []
    for g, point in enumerate(_grid_points(part)):
        grid_values = dict(zip((d.key for d in part.grid_dims), point))
        for r in range(part.n_samples):
            scenario = copy.deepcopy(dict(part.base))
            values: dict[str, Any] = {}
            for dim in part.dimensions:
                rng = dim.stream(campaign.sampler_seed, part.index, r)
                _apply(dim, scenario, values, grid_values.get(dim.key), rng, profile)
            if "seed" not in values:
                rng = Dimension(key="seed", path=("seed",), mode="draw").stream(campaign.sampler_seed, part.index, r)
                scenario["seed"] = int(rng.integers(0, SEED_MAX))
            out.append((g * part.n_samples + r, values, scenario))
    return out


def _scenario_for(part: Part, scenario: Mapping[str, Any], controller: str) -> dict:
    """The sample flown by ``controller``: what ``quadsitl fly --controller`` would fly,
    or the campaign's profile for that controller."""
    sc = copy.deepcopy(dict(scenario))
    if controller in part.controller_profiles:
        sc["controller_profile"] = copy.deepcopy(dict(part.controller_profiles[controller]))
    elif controller != sc.get("controller", DEFAULT_CHOICE):
        sc["controller_profile"] = {}
    sc["controller"] = controller
    return sc


def flights(campaign: Campaign, *, validate: bool = True) -> list[FlightTask]:
    """Every flight of the campaign, in row order; validated unless ``validate`` is False."""
    try:
        return _flights(campaign, validate)
    except CampaignError as exc:
        if exc.source is not None:
            raise
        raise CampaignError(exc.key, exc.reason, source=str(campaign.source)) from None


def _flights(campaign: Campaign, validate: bool) -> list[FlightTask]:
    tasks: list[FlightTask] = []
    src = str(campaign.source)
    for part in campaign.parts:
        if validate:
            _check_dimensions(campaign, part)
        for sample, values, scenario in sample_part(campaign, part):
            if validate and sample == 0:
                # every controller on a whole sample: the kind of reference it must fly (a
                # trajectory or a path) is known only once the reference dimension is drawn
                for ctrl in part.controllers:
                    _check_scenario(_scenario_for(part, scenario, ctrl), src, f"{part.name} sample 0",
                                    key="controllers", controller=True)
            elif validate:  # the controllers' own part was checked on the first sample
                _check_scenario(_scenario_for(part, scenario, part.controllers[0]), src,
                                f"{part.name} sample {sample}")
            for ctrl in part.controllers:
                sc = _scenario_for(part, scenario, ctrl)
                tasks.append(FlightTask(row=len(tasks), part=part.name, sample=sample, controller=ctrl,
                                        seed=int(sc["seed"]), values=values, scenario=sc, source=src))
    return tasks


def _check_dimensions(campaign: Campaign, part: Part) -> None:
    """Each dimension alone on the base, so that an error names the dimension's key; flown
    by whichever controller flies the base's reference (``paper``), as the controllers are
    checked on the first whole sample."""
    src = str(campaign.source)
    _check_scenario(_scenario_for(part, part.base, DEFAULT_CHOICE), src, "base", key="base")
    profile = _profile_base(part.base, campaign.source)
    for dim in part.dimensions:
        sc = copy.deepcopy(dict(part.base))
        rng = dim.stream(campaign.sampler_seed, part.index, 0)
        _apply(dim, sc, {}, dim.grid[0] if dim.grid else None, rng, profile)
        _check_scenario(_scenario_for(part, sc, DEFAULT_CHOICE), src, "", key=dim.where,
                        dim=dim, controller=dim.path[0] in ("vehicle", "vehicle_overrides", "model_error", "rates"))


def _check_scenario(sc: Mapping[str, Any], source: str, what: str, *, key: str = "",
                    dim: Dimension | None = None, controller: bool = False) -> None:
    from quadsitl.control.registry import UnknownControllerName
    from quadsitl.runtime.flight import build_controller
    from quadsitl.runtime.vehicle_model import vehicle_model_from_profile
    from quadsitl.scenario import scenario_from_mapping

    try:
        scenario = scenario_from_mapping(sc, source)
        if scenario.is_path:
            from mission.paths import path_reference_from_spec

            path_reference_from_spec(scenario.reference_spec)
        else:
            from mission.trajectory_specs import trajectory_from_spec

            trajectory_from_spec(scenario.reference_spec)
        if controller:
            model = vehicle_model_from_profile(scenario.vehicle, scenario.model_error)
            build_controller(scenario.controller, model, dict(scenario.controller_profile),
                             scenario.rates.controller_hz)
    except (SchemaError, UnknownControllerName, ValueError, TypeError) as exc:
        if isinstance(exc, CampaignError):
            raise
        detail = str(exc).removeprefix(f"{source}: ")
        if dim is not None and dim.draw is not None and dim.draw.numeric and isinstance(exc, SchemaError) \
                and exc.key_path.startswith(_scenario_key(dim)):
            raise CampaignError(key, f"a {dim.draw.kind} range on a field that is not a number: {detail}") from None
        raise CampaignError(key or f"{what}: scenario", detail) from None


def _scenario_key(dim: Dimension) -> str:
    out = ""
    for p in dim.path:
        out += f"[{p}]" if isinstance(p, int) else (f".{p}" if out else p)
    return out
