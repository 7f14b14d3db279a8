"""Campaign files: key paths, distributions, and bad files refused with the key named."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from quadsitl.campaign.sampler import flights
from quadsitl.campaign.spec import CampaignError, load_campaign, parse_draw, parse_key_path
from quadsitl.cli import main

from .conftest import TINY, write_campaign


def test_key_paths_parse_keys_and_indices() -> None:
    assert parse_key_path("wind.gusts[0].peak_ned_m_s") == ("wind", "gusts", 0, "peak_ned_m_s")
    assert parse_key_path("a[1][2].b") == ("a", 1, 2, "b")
    for bad in ("a..b", "[0].a", "a."):
        with pytest.raises(ValueError):
            parse_key_path(bad)


def test_distributions_draw_inside_their_ranges() -> None:
    rng = np.random.default_rng(0)
    u = parse_draw({"uniform": [1.0, 2.0]}, "k")
    lu = parse_draw({"log_uniform": [0.5, 2.0]}, "k")
    nc = parse_draw({"normal": [1.0, 0.5], "clip": [0.9, 1.1]}, "k")
    it = parse_draw({"int": [3, 5]}, "k")
    ch = parse_draw(["a", "b"], "k")
    xs = [u(rng) for _ in range(200)]
    assert 1.0 <= min(xs) and max(xs) <= 2.0
    ls = [lu(rng) for _ in range(400)]
    assert 0.5 <= min(ls) and max(ls) <= 2.0
    # log-uniform: as many draws below 1 as above (the geometric middle)
    assert abs(sum(x < 1.0 for x in ls) - 200) < 50
    assert all(0.9 <= nc(rng) <= 1.1 for _ in range(100))
    assert {it(rng) for _ in range(100)} == {3, 4, 5}
    assert {ch(rng) for _ in range(50)} == {"a", "b"}


BAD = {
    # (replace this text of TINY, with that) → the key the error must name
    "unknown key path": ("  model_error.mass_scale:", "  model_error.mass_scael:", "dimensions.model_error.mass_scael"),
    "unknown nested key": ("  wind.steady_ned_m_s:", "  wind.steddy:", "dimensions.wind.steddy"),
    "unknown profile key": ("  vehicle_overrides.sensors.imu.gyro_noise_density_rad_s_rthz:",
                            "  vehicle_overrides.sensors.imu.gyro_nois:", "dimensions.vehicle_overrides.sensors.imu.gyro_nois"),
    "range on a string": ("  model_error.mass_scale: {uniform: [0.97, 1.03]}",
                          "  vehicle_overrides.sensors.position_source: {uniform: [0.0, 1.0]}",
                          "dimensions.vehicle_overrides.sensors.position_source"),
    "range on a missing string field": ("  model_error.mass_scale: {uniform: [0.97, 1.03]}",
                                        "  name: {uniform: [0.0, 1.0]}", "dimensions.name"),
    "empty controllers": ("    controllers: [pid, gpi]", "    controllers: []", "parts[0].controllers"),
    "unknown controller": ("    controllers: [pid, tfl]", "    controllers: [pid, lqr]", "parts[1].controllers[1]"),
    "bad range": ("{uniform: [0.97, 1.03]}", "{uniform: [1.03]}", "dimensions.model_error.mass_scale.uniform"),
    "unknown generator": ("{generate: vector,", "{generate: vectr,", "dimensions.wind.steady_ned_m_s.generate"),
    "bad family": ("families: [circle, figure8]", "families: [circle, square]", "parts[0].dimensions.reference"),
    "index not in base": ("  model_error.mass_scale:", "  faults[0].fraction:", "dimensions.faults[0].fraction"),
    "unknown top key": ("sampler_seed: 3", "sampler_sed: 3", "sampler_sed"),
}


@pytest.mark.parametrize("case", sorted(BAD))
def test_bad_files_are_refused_naming_the_key(tmp_path: Path, case: str) -> None:
    old, new, key = BAD[case]
    assert old in TINY
    p = write_campaign(tmp_path, TINY.replace(old, new, 1))
    with pytest.raises(CampaignError) as info:
        flights(load_campaign(p))
    assert info.value.key.startswith(key), str(info.value)
    assert str(p) in str(info.value)


def test_cli_refuses_a_bad_file_with_exit_2_before_any_flight(tmp_path: Path, capsys) -> None:
    p = write_campaign(tmp_path, TINY.replace("    controllers: [pid, gpi]", "    controllers: []"))
    out = tmp_path / "out"
    assert main(["campaign", str(p), "--out", str(out), "--workers", "1"]) == 2
    assert "parts[0].controllers" in capsys.readouterr().err
    assert not out.exists()


def test_every_sample_is_a_scenario_fly_accepts(tiny_campaign: Path) -> None:
    from quadsitl.scenario import scenario_from_mapping

    tasks = flights(load_campaign(tiny_campaign))
    assert [t.row for t in tasks] == list(range(2 * 2 + 1 * 2))
    for t in tasks:
        sc = scenario_from_mapping(t.scenario, t.source)
        assert sc.controller == t.controller and sc.seed == t.seed
    # the two controllers of a sample fly the same scenario and the same seed (the same noise)
    a, b = tasks[0], tasks[1]
    assert a.sample == b.sample and a.seed == b.seed
    assert {**a.scenario, "controller": None, "controller_profile": None} == \
        {**b.scenario, "controller": None, "controller_profile": None}
    # `times` scales the profile's value (iris gyro noise density 0.00018665)
    k = "vehicle_overrides.sensors.imu.gyro_noise_density_rad_s_rthz"
    assert all(0.5 * 0.00018665 <= t.values[k] <= 2.0 * 0.00018665 for t in tasks)


def test_sampling_is_fixed_by_file_and_seed_alone(tmp_path: Path, tiny_campaign: Path) -> None:
    one = flights(load_campaign(tiny_campaign))
    assert flights(load_campaign(tiny_campaign)) == one
    # more samples keep the first ones; another dimension leaves the others' draws alone
    more = {(t.part, t.sample, t.controller): t for t in flights(load_campaign(tiny_campaign, n_samples=4))}
    for t in one:
        assert more[(t.part, t.sample, t.controller)].scenario == t.scenario
    extra = write_campaign(tmp_path, TINY.replace(
        "  model_error.mass_scale:", "  model_error.arm_scale: {uniform: [0.95, 1.05]}\n  model_error.mass_scale:"), "x.yaml")
    for a, b in zip(one, flights(load_campaign(extra))):
        assert b.values["model_error.mass_scale"] == a.values["model_error.mass_scale"]
        assert b.scenario["reference"] == a.scenario["reference"]
    other = write_campaign(tmp_path, TINY.replace("sampler_seed: 3", "sampler_seed: 4"), "y.yaml")
    assert flights(load_campaign(other))[0].values != one[0].values


def test_a_part_flown_alone_keeps_its_samples(tiny_campaign: Path) -> None:
    whole = {(t.part, t.sample, t.controller): t.scenario for t in flights(load_campaign(tiny_campaign))}
    alone = flights(load_campaign(tiny_campaign, parts=["path"]))
    assert {t.part for t in alone} == {"path"} and alone
    for t in alone:
        assert t.scenario == whole[(t.part, t.sample, t.controller)]
    with pytest.raises(CampaignError, match="no part named 'nope'"):
        load_campaign(tiny_campaign, parts=["nope"])


def test_grid_dimensions_multiply_and_share_the_random_draws(tmp_path: Path) -> None:
    p = write_campaign(tmp_path, TINY.replace(
        "  model_error.mass_scale: {uniform: [0.97, 1.03]}",
        "  model_error.mass_scale: {uniform: [0.97, 1.03]}\n  model_error.arm_scale: {grid: [0.98, 1.0, 1.02]}"))
    tasks = [t for t in flights(load_campaign(p)) if t.part == "traj" and t.controller == "pid"]
    assert len(tasks) == 3 * 2
    assert sorted({t.scenario["model_error"]["arm_scale"] for t in tasks}) == [0.98, 1.0, 1.02]
    # sample r at every grid point has the same random draws
    by_r = {}
    for t in tasks:
        by_r.setdefault(t.sample % 2, set()).add(t.values["model_error.mass_scale"])
    assert all(len(v) == 1 for v in by_r.values())
    assert not math.isclose(*[next(iter(v)) for v in by_r.values()])
