"""Scenario files: resolved into typed objects; bad files name the key that is wrong."""

from __future__ import annotations

import json
import math
from pathlib import Path

import pytest

from firmware_sim.bus import RotorThrustLoss, SensorDropout, SensorId
from qsconfig import SchemaError
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile
from quadsitl.scenario import ModelError, deep_merge, load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "mission" / "examples"


def _write(tmp_path: Path, text: str) -> Path:
    p = tmp_path / "s.yaml"
    p.write_text(text)
    return p


def test_example_hover_resolves() -> None:
    sc = load_scenario(EXAMPLES / "hover.yaml")
    assert sc.vehicle.name == "iris" and sc.controller == "pid"
    assert sc.reference_spec["kind"] == "hover"
    assert sc.wind.steady_ned_m_s == (1.0, 0.5, 0.0)


def test_overrides_apply_to_every_rotor_and_noise_can_be_switched_off(tmp_path) -> None:
    p = _write(tmp_path, """
vehicle: iris
vehicle_overrides: {rotors: {time_constant_s: 0.02}}
sensor_noise: false
reference: {kind: hover, pos_ned_m: [0, 0, -1]}
faults:
  - {kind: rotor_thrust_loss, rotor_index: 2, fraction: 0.25, start_s: 3}
  - {kind: sensor_dropout, sensor: position, start_s: 1, end_s: 2}
""")
    sc = load_scenario(p)
    assert all(r.time_constant_s == 0.02 for r in sc.vehicle.rotors)
    imu = sc.vehicle.sensors.imu
    assert imu.gyro_noise_density_rad_s_rthz == 0.0 and imu.accel_bias_random_walk_m_s3_rthz == 0.0
    assert sc.vehicle.sensors.gps.pos_noise_std_m == 0.0
    assert sc.faults == (
        RotorThrustLoss(rotor_index=2, fraction=0.25, start_us=3_000_000),
        SensorDropout(sensor=SensorId.POSITION, start_us=1_000_000, end_us=2_000_000),
    )


@pytest.mark.parametrize(
    ("body", "key_path"),
    [
        ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nduraton_s: 3\n", "duraton_s"),
        ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nduration_s: -1\n", "<root>"),
        ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nmodel_error: {mass_scale: 0}\n", "model_error"),
        ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nvehicle_overrides: {mass_kg: -1}\n",
         "vehicle_overrides.mass_kg"),
        ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nfaults: [{kind: melt, sensor: imu}]\n", "faults[0].kind"),
        ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nfaults: [{kind: rotor_thrust_loss, rotor_index: 7}]\n",
         "faults[0].rotor_index"),
        ("reference: {pos_ned_m: [0, 0, -1]}\n", "reference.kind"),
        ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nstart: {pos_ned_m: [0, 0, 1]}\n", "start"),
    ],
)
def test_bad_scenarios_name_the_key(tmp_path, body: str, key_path: str) -> None:
    with pytest.raises(SchemaError) as info:
        load_scenario(_write(tmp_path, body))
    assert info.value.key_path == key_path


@pytest.mark.parametrize(("overrides", "key_path", "said"), [
    ("{mass_kg: -1}", "vehicle_overrides.mass_kg", "must be > 0"),
    ("{mass_kg: .nan}", "vehicle_overrides.mass_kg", "must be finite"),
    ("{mass_kg: heavy}", "vehicle_overrides.mass_kg", "must be a number, got 'heavy'"),
    ("{masss_kg: 2}", "vehicle_overrides.masss_kg", "unknown key"),
    ("{rotors: {max_thrust_n: -3}}", "vehicle_overrides.rotors.max_thrust_n", "must be > 0"),
    ("{rotors: {max_thrust_n: 2.0}}", "vehicle_overrides.rotors", "must exceed the weight"),
    ("{sensors: {gps: {rate_hz: true}}}", "vehicle_overrides.sensors.gps.rate_hz", "must be a number"),
])
def test_a_bad_override_blames_the_scenario_not_the_profile(tmp_path, overrides, key_path, said) -> None:
    # The value came from the scenario, so the scenario file and its key are named.
    p = _write(tmp_path, f"vehicle_overrides: {overrides}\nreference: {{kind: hover, pos_ned_m: [0, 0, -1]}}\n")
    with pytest.raises(SchemaError) as info:
        load_scenario(p)
    assert (info.value.source, info.value.key_path) == (str(p), key_path)
    assert said in info.value.reason and "iris.yaml" in info.value.reason


def test_a_bad_profile_is_blamed_on_the_profile_file(tmp_path) -> None:
    (tmp_path / "heavy.yaml").write_text("vehicle: {name: x, mass_kg: -1, inertia_kg_m2: [[1, 0, 0], [0, 1, 0], [0, 0, 1]]}\n")
    p = _write(tmp_path, "vehicle: heavy.yaml\nvehicle_overrides: {seed: 3}\n"
                         "reference: {kind: hover, pos_ned_m: [0, 0, -1]}\n")
    with pytest.raises(SchemaError) as info:
        load_scenario(p)
    assert info.value.source == str(tmp_path / "heavy.yaml") and info.value.key_path == "vehicle"
    assert "mass_kg: must be > 0" in info.value.reason


def test_a_profile_the_overrides_complete_is_flown(tmp_path) -> None:
    (tmp_path / "bare.yaml").write_text("vehicle: {name: x, inertia_kg_m2: [[1, 0, 0], [0, 1, 0], [0, 0, 1]],"
                                        " layout: {kind: x, arm_length_m: 0.3, max_thrust_n: 5.0}}\n")
    p = _write(tmp_path, "vehicle: bare.yaml\nvehicle_overrides: {mass_kg: 1.2}\n"
                         "reference: {kind: hover, pos_ned_m: [0, 0, -1]}\n")
    assert load_scenario(p).vehicle.mass_kg == 1.2
    with pytest.raises(SchemaError) as info:  # alone, it lacks its mass
        load_scenario(_write(tmp_path, "vehicle: bare.yaml\nreference: {kind: hover, pos_ned_m: [0, 0, -1]}\n"))
    assert (info.value.source, info.value.key_path) == (str(tmp_path / "bare.yaml"), "vehicle.mass_kg")


def test_broken_yaml_is_a_schema_error_with_a_line(tmp_path) -> None:
    with pytest.raises(SchemaError) as info:
        load_scenario(_write(tmp_path, "reference: {kind: hover\n"))
    assert info.value.key_path.startswith("line ")


def test_model_error_scales_what_the_controller_believes() -> None:
    sc = load_scenario(EXAMPLES / "hover.yaml")
    m = vehicle_model_from_profile(sc.vehicle, ModelError(mass_scale=1.01, inertia_scale=1.1, arm_scale=0.9))
    assert m.mass_kg == pytest.approx(1.01 * sc.vehicle.mass_kg)
    assert m.inertia_kg_m2[2][2] == pytest.approx(1.1 * sc.vehicle.inertia_kg_m2[2][2])
    r0, p0 = m.rotors[0], sc.vehicle.rotors[0]
    assert math.hypot(*r0.pos_frd_m[:2]) == pytest.approx(0.9 * math.hypot(*p0.pos_frd_m[:2]))


def test_deep_merge_keeps_the_base_unchanged() -> None:
    base = {"a": {"b": 1, "c": [{"x": 1}, {"x": 2}]}}
    merged = deep_merge(base, {"a": {"c": {"x": 5}}})
    assert merged == {"a": {"b": 1, "c": [{"x": 5}, {"x": 5}]}}
    assert base == {"a": {"b": 1, "c": [{"x": 1}, {"x": 2}]}}


# --------------------------------------------------------------------------- controller vs reference
HOVER = "reference: {kind: hover, pos_ned_m: [0, 0, -1]}\n"
CIRCLE = ("reference: {kind: path, path: {kind: circle, center_ned_m: [0, 0, -2], radius_m: 2},"
          " motion: {mode: speed, speed_m_s: [1.0]}}\n")


@pytest.mark.parametrize(("body", "controller"), [(HOVER, "gpi"), (CIRCLE, "tfl")])
def test_the_paper_controllers_fly_a_scenario_that_names_none(tmp_path, body, controller) -> None:
    assert load_scenario(_write(tmp_path, body)).controller == controller
    assert load_scenario(_write(tmp_path, "controller: paper\n" + body)).controller == controller


@pytest.mark.parametrize(("body", "said"), [
    ("controller: tfl\n" + HOVER, "tfl cannot fly a trajectory reference"),
    ("controller: gpi\n" + CIRCLE, "gpi cannot fly a path reference"),
    ("controller: lqr\n" + HOVER, "unknown controller 'lqr'"),
])
def test_a_controller_that_cannot_fly_the_reference_is_refused_at_load(tmp_path, body, said) -> None:
    with pytest.raises(SchemaError, match=said) as err:
        load_scenario(_write(tmp_path, body))
    assert err.value.key_path == "controller"


@pytest.mark.parametrize(("args", "said"), [
    (["--controller", "gpi"], "--controller gpi: gpi cannot fly a path reference"),
    (["--controller", "nope"], "unknown controller 'nope'"),
])
def test_fly_refuses_a_controller_override_that_cannot_fly_it_with_exit_2(args, said, capsys) -> None:
    from quadsitl.cli import main

    assert main(["fly", str(EXAMPLES / "tfl-circle.yaml"), *args]) == 2
    assert said in capsys.readouterr().err


def test_fly_refuses_gains_that_do_not_build_naming_the_key(tmp_path, capsys) -> None:
    from quadsitl.cli import main

    p = _write(tmp_path, "controller: gpi\ncontroller_profile: {x: {omega_rad_s: -1}}\n" + HOVER)
    assert main(["fly", str(p)]) == 2
    assert "controller_profile.x: omega_rad_s must be > 0" in capsys.readouterr().err


@pytest.mark.parametrize(("start", "said"), [
    ("[0, 0, 0]", "too close to a centre of curvature"),  # on the circle's axis
    ("[30, 0, -2]", "27.00 m from the path"),
])
def test_fly_refuses_a_path_tfl_cannot_engage_from_the_start_and_the_pid_flies_it(tmp_path, capsys, start, said) -> None:
    # TFL engages only near its path and nothing in a scenario brings the vehicle nearer: it
    # held the whole flight (status cannot_engage) and exited 0; the metrics' along-path speed
    # divided by G_λ = 0 on the axis (ZeroDivisionError). Now: exit 2 before flight, with why.
    from quadsitl.cli import main

    body = f"start: {{pos_ned_m: {start}}}\nduration_s: 2\n" + CIRCLE.replace("radius_m: 2", "radius_m: 3")
    p = _write(tmp_path, body)
    assert main(["fly", str(p)]) == 2
    err = capsys.readouterr().err
    assert "start.pos_ned_m: tfl cannot engage the path from the start" in err and said in err, err
    # the PID approaches a path first: it flies the same file, and its metrics are numbers
    assert main(["fly", str(p), "--controller", "pid", "--json"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["controller"] == "pid" and all(math.isfinite(out[k]) for k in ("rms_transverse_err_m", "rms_speed_err_m_s"))


@pytest.mark.parametrize(("scenario", "profile", "file", "said"), [
    ("reference: {kind: hover, pos_ned_m: [0, 0, -1]\n", None, "s.yaml", "line 2, column 1: YAML syntax error"),
    ("reference: {kind: hover, pos_ned_m: [0, 0, .nan]}\n", None, "s.yaml", "reference.pos_ned_m[2]: must be finite"),
    ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nduration_s: '3'\n", None, "s.yaml",
     "duration_s: must be a number, got '3'"),
    ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nsensor_noise: 1\n", None, "s.yaml",
     "sensor_noise: must be true or false, got 1"),
    ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\nvehicle_overrides: {mass_kg: .inf}\n", None, "s.yaml",
     "vehicle_overrides.mass_kg: must be finite"),
    ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\ncontroller: pid\ncontroller_profile: p.yaml\n",
     "vel_p_xy: .nan\n", "p.yaml", "p.yaml: vel_p_xy: must be finite"),
    ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\ncontroller: pid\ncontroller_profile: p.yaml\n",
     "vel_pxy: 3\n", "p.yaml", "p.yaml: vel_pxy: unknown key"),
    ("reference: {kind: hover, pos_ned_m: [0, 0, -1]}\ncontroller: pid\ncontroller_profile: p.yaml\n",
     "vel_p_xy: [\n", "p.yaml", "YAML syntax error"),
])
def test_fly_refuses_a_bad_file_naming_the_file_and_key_with_exit_2(tmp_path, capsys, scenario, profile,
                                                                     file, said) -> None:
    # The file named is the one that holds the bad value: a controller profile file, not
    # the scenario that points at it.
    from quadsitl.cli import main

    if profile is not None:
        (tmp_path / "p.yaml").write_text(profile)
    assert main(["fly", str(_write(tmp_path, scenario))]) == 2
    err = capsys.readouterr().err
    assert str(tmp_path / file) in err and said in err and "Traceback" not in err
