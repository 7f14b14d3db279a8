"""Every command in the README is run by a test (issue 17).

The README's commands are every line of its ``sh`` code blocks (a trailing ``# comment``
dropped) and every inline ``python bench/...`` command of its prose. ``RUN_BY`` maps each to
the tests that run it — as written, or with only paths, ports, sizes, durations or the speed
swapped for test ones (each test says which). A README command without an entry fails, and so
does an entry whose command left the README or whose test does not exist: the rule stays true
as the README changes.
"""

from __future__ import annotations

import ast
import re
import shlex
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
README = ROOT / "README.md"

E2E = "tests/peers/test_mission_e2e.py"
CAMPAIGN = "tests/quadsitl/campaign/test_readme_campaign.py"
FLIGHT = "tests/quadsitl/log/test_real_flight.py"
BENCH = "tests/bench/test_bench_commands.py"
DOCKER = "tests/docker/test_docker_files.py"
THIS = "tests/test_readme.py"

RUN_BY: dict[str, tuple[str, ...]] = {
    # Two commands: CI (.ci/run) runs both, on a fresh clone
    'python3 -m venv .venv && . .venv/bin/activate && pip install -e ".[test]"':
        (f"{THIS}::test_ci_runs_the_readme_install_and_test_commands",),
    "quadsitl up": ("tests/quadsitl/cli/test_up.py::test_defaults_and_values",
                    "tests/peers/test_pymavlink_peer.py::test_heartbeat_rate_in_simulated_time"),
    "python -m pytest": (f"{THIS}::test_ci_runs_the_readme_install_and_test_commands",),
    # Docker: no engine on this project's machines; the files and the command lines are checked
    "docker build -f docker/Dockerfile -t quadsitl .": (
        f"{DOCKER}::test_readme_docker_commands_match_the_files_and_run",
        f"{DOCKER}::test_every_copied_file_exists_and_they_hold_every_installed_package"),
    "docker run --rm -v quadsitl-state:/state quadsitl key new /state/signing.key --passphrase WORD": (
        f"{DOCKER}::test_readme_docker_commands_match_the_files_and_run",),
    "docker run --rm -p 18570:18570/udp -p 14580:14580/udp -v quadsitl-state:/state quadsitl": (
        f"{DOCKER}::test_readme_docker_commands_match_the_files_and_run",
        f"{DOCKER}::test_entrypoint_is_the_console_script_and_cmd_is_a_valid_up"),
    "docker compose -f docker/compose.yaml up --build": (
        f"{DOCKER}::test_readme_docker_commands_match_the_files_and_run",
        f"{DOCKER}::test_compose_builds_this_dockerfile_and_runs_a_valid_up"),
    # Flying a scenario headless
    "quadsitl fly mission/examples/hover.yaml --json": ("tests/scenarios/test_hover.py::test_hover_takes_off_from_the_ground_and_holds",),
    "quadsitl fly mission/examples/step.yaml --controller gpi --seed 7": (
        "tests/scenarios/test_hover.py::test_fly_cli_overrides_the_controller_and_the_seed",),
    "quadsitl fly mission/examples/tfl-paper.yaml --json --plot fig3.png --rrd tfl.rrd": (
        f"{FLIGHT}::test_fly_plot_writes_fig3_and_json_rrd_beside_it",),
    # Campaigns
    "quadsitl campaign mission/examples/campaigns/small.yaml --out campaigns/small": (
        f"{CAMPAIGN}::test_small_campaign_writes_rows_summary_and_figures",),
    "quadsitl campaign replay campaigns/small 3 --rrd row3.rrd": (f"{CAMPAIGN}::test_replay_row_3_bit_for_bit_and_record_it",),
    "quadsitl campaign replay campaigns/small 3 --scenario-out row3.yaml && quadsitl fly row3.yaml": (
        f"{CAMPAIGN}::test_replay_scenario_out_then_fly_it",),
    "quadsitl campaign summary campaigns/small --map wind.steady_ned_m_s.horizontal_m_s reference.speed_m_s": (
        f"{CAMPAIGN}::test_summary_with_a_map_rewrites_the_table_and_figures",),
    "ray start --head --port 6379 --num-cpus 2": (f"{CAMPAIGN}::test_a_ray_cluster_flies_the_same_rows",),
    "quadsitl campaign mission/examples/campaigns/small.yaml --out campaigns/small-ray --ray 127.0.0.1:6379": (
        f"{CAMPAIGN}::test_a_ray_cluster_flies_the_same_rows",),
    "ray stop": (f"{CAMPAIGN}::test_a_ray_cluster_flies_the_same_rows",),
    # Missions
    "quadsitl mission validate mission/examples/missions/tfl-paper.yaml": (
        "tests/quadsitl/cli/test_mission.py::test_example_missions_validate",),
    "quadsitl up &": (f"{E2E}::test_tfl_paper_scenario_flies_through_the_daemon",),
    "quadsitl mission upload mission/examples/missions/tfl-paper.yaml": (f"{E2E}::test_tfl_paper_scenario_flies_through_the_daemon",),
    "quadsitl mission start": (f"{E2E}::test_tfl_paper_scenario_flies_through_the_daemon",),
    "quadsitl mission download out.plan": (f"{E2E}::test_mavsdk_missionraw_imports_our_plan_and_uploads_it",),
    "quadsitl mission convert a.yaml a.plan --global": (f"{E2E}::test_mavsdk_missionraw_imports_our_plan_and_uploads_it",
                                                        "tests/quadsitl/cli/test_mission.py::test_convert_round_trips_the_examples"),
    # Reports and recordings
    "quadsitl fly mission/examples/tfl-paper.yaml --rrd tfl.rrd --series tfl.npz --plot fig3.png": (
        f"{FLIGHT}::test_rrd_of_a_real_flight_has_every_entity_at_the_logging_rate",
        f"{FLIGHT}::test_rrd_and_npz_of_the_same_flight_agree"),
    "rerun tfl.rrd": (f"{FLIGHT}::test_the_rerun_viewer_loads_the_recording",),
    "quadsitl up --rerun": ("tests/quadsitl/log/test_rerun_live.py::test_up_rerun_streams_the_scene_and_plots_to_a_viewer",),
    "quadsitl up --tlog flight.tlog": ("tests/peers/test_pymavlink_peer.py::test_tlog_records_both_directions_and_sigint_stops_cleanly",),
    "quadsitl report tfl.npz --out report/": (f"{FLIGHT}::test_report_of_the_tfl_flight_draws_fig3_from_tfl_signals",),
    # Benchmarks
    "python bench/bench_plant.py": (f"{BENCH}::test_bench_plant_quick",),
    "python bench/bench_build.py": (f"{BENCH}::test_bench_build_short",),
    "python bench/bench_fly.py": (f"{BENCH}::test_bench_fly_short",),
    "python bench/bench_campaign.py": (f"{BENCH}::test_bench_campaign_on_a_short_small_campaign",),
    "python bench/bench_config.py": (f"{BENCH}::test_bench_config_one_scenario",),
    "python bench/bench_planning.py --daemon": (f"{BENCH}::test_bench_planning_quick_with_the_daemon",),
    "python bench/bench_planning.py": (f"{BENCH}::test_bench_planning_quick_with_the_daemon",),  # its first part
    "python bench/bench_gpi.py": (f"{BENCH}::test_bench_gpi_quick",),
    "python bench/gps_loop_response.py": (f"{BENCH}::test_gps_loop_response_prints_both_loops",),
    "python bench/gps_loop_response.py --tau 0.038 --real 2 --rate-loop 25": (f"{BENCH}::test_gps_loop_response_prints_both_loops",),
    "python bench/bench_kernels.py": ("tests/bench/test_bench_kernels_rotorpy.py::test_bench_kernels_short",),
    'pip install -e ".[bench]" && python bench/bench_rotorpy.py': (
        "tests/bench/test_bench_kernels_rotorpy.py::test_the_bench_extra_pins_rotorpy_and_the_test_extra_does_not_carry_it",
        "tests/bench/test_bench_kernels_rotorpy.py::test_without_rotorpy_the_script_says_how_to_install_it",
        "tests/bench/test_bench_kernels_rotorpy.py::test_the_quadsitl_half_flies_the_circle"),
    "python bench/bench_fuzz_link.py --count 1000000": ("tests/peers/test_fuzz_daemon.py::test_ten_thousand_fuzzed_datagrams_against_the_daemon",),
    "python bench/bench_logging.py": (f"{BENCH}::test_bench_logging_short",),
    "python bench/bench_tfl.py": (f"{BENCH}::test_bench_tfl_short",),
    "python bench/bench_daemon.py": (f"{BENCH}::test_bench_daemon_short",),
    "python bench/bench_telemetry.py": (f"{BENCH}::test_bench_telemetry_short",),
    "python bench/bench_clock.py": (f"{BENCH}::test_bench_clock_short",),
    "python bench/bench_default_cpu.py": (f"{BENCH}::test_bench_default_cpu_quick",),
}


def _normal(command: str) -> str:
    return " ".join(command.split())


def readme_commands(text: str) -> list[str]:
    """The README's commands, in order, each once."""
    found: list[str] = []
    for block in re.findall(r"^```sh\n(.*?)^```", text, re.S | re.M):
        for line in block.splitlines():
            line = re.sub(r"\s+#\s.*$", "", line).strip()  # a trailing comment (`# all cores`)
            if line:
                found.append(_normal(line))
    found += [_normal(c) for c in re.findall(r"`(python bench/[^`]+)`", text)]
    return list(dict.fromkeys(found))


def _test_names(path: Path) -> set[str]:
    tree = ast.parse(path.read_text())
    return {n.name for n in tree.body if isinstance(n, ast.FunctionDef | ast.AsyncFunctionDef) and n.name.startswith("test_")}


def test_every_readme_command_is_run_by_a_test() -> None:
    commands = readme_commands(README.read_text())
    assert len(commands) >= 30  # the scan finds the README's blocks at all
    missing = [c for c in commands if c not in RUN_BY]
    assert not missing, f"README commands no test runs (add the test, then its entry in RUN_BY): {missing}"
    stale = [c for c in RUN_BY if c not in commands]
    assert not stale, f"RUN_BY entries for commands the README no longer has: {stale}"


def test_every_test_named_for_a_command_exists() -> None:
    names: dict[str, set[str]] = {}
    for command, tests in RUN_BY.items():
        assert tests, command
        for node in tests:
            path, _, name = node.partition("::")
            if path not in names:
                assert (ROOT / path).is_file(), (command, node)
                names[path] = _test_names(ROOT / path)
            assert name in names[path], f"{command!r}: no test {node}"


def test_the_scan_finds_commands_comments_and_inline_benches() -> None:
    text = ("x\n```sh\nquadsitl a   --b  # why\n\nquadsitl c\n```\n```yaml\nk: v\n```\n"
            "run `python bench/b.py --n 3` and `quadsitl d`\n```sh\nquadsitl a --b\n```\n")
    assert readme_commands(text) == ["quadsitl a --b", "quadsitl c", "python bench/b.py --n 3"]


def test_ci_runs_the_readme_install_and_test_commands() -> None:
    ci = [ln.strip() for ln in (ROOT / ".ci" / "run").read_text().splitlines() if ln.strip() and not ln.startswith("#")]
    install = 'python3 -m venv .venv && . .venv/bin/activate && pip install -e ".[test]"'
    assert install in readme_commands(README.read_text())
    venv, activate, pip = (shlex.split(part) for part in install.split(" && "))
    assert shlex.split(ci[ci.index(" ".join(venv))]) == venv and " ".join(activate) in ci
    assert shlex.split('python -m pip install -e ".[test]"') in [shlex.split(ln) for ln in ci]  # pip, as the venv's python runs it
    assert pip == ["pip", "install", "-e", ".[test]"]
    assert ci[-1] == "python -m pytest"  # exactly the README's test command, last
