"""The README's ``python bench/...`` commands, each run as a script from the repository root in
its quick form (sizes and durations cut, nothing else changed): it exits 0 and every figure it
prints parses and is sane (positive, finite, counts that add up). No timing thresholds: the
figures themselves belong to the benches."""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path

import pytest
import yaml

ROOT = Path(__file__).resolve().parents[2]
NUM = r"(-?[\d.]+|inf)"


def run_bench(*argv: str, timeout_s: float = 240.0) -> str:
    proc = subprocess.run([sys.executable, *argv], cwd=ROOT, capture_output=True, text=True, timeout=timeout_s,
                          check=False)
    assert proc.returncode == 0, proc.stdout + proc.stderr
    return proc.stdout


def _positive(*xs: float) -> None:
    for x in xs:
        assert math.isfinite(x) and x > 0, xs


def test_bench_plant_quick() -> None:
    out = run_bench("bench/bench_plant.py", "--quick")
    runs = re.findall(rf"^  (.+?)\s*: 0\.5 s simulated in {NUM} s wall -> real-time factor\s+{NUM}x\s+\({NUM} µs per tick\)$",
                      out, re.M)
    assert [r[0] for r in runs] == ["calm air", "Dryden turbulence", "calm air, truth read every tick"], out
    for _, wall, rtf, tick in runs:
        _positive(float(wall), float(rtf), float(tick))
        assert float(rtf) * float(tick) == pytest.approx(1000.0, rel=0.02)  # x real time × µs per 1 ms tick
    pieces = re.findall(rf"^  (.+?)\s+{NUM} µs x\s+{NUM}/s =\s+{NUM} ms/s$", out, re.M)
    assert len(pieces) >= 10 and any(p[0].startswith("step_physics total") for p in pieces), out
    for _, us, per_s, ms in pieces:
        _positive(float(us))
        assert float(ms) == pytest.approx(float(us) * float(per_s) / 1e3, abs=0.01)
    assert re.search(rf"step_physics \+ sensor polls ≈ {NUM} ms per simulated second", out), out


def test_bench_fly_short() -> None:
    out = run_bench("bench/bench_fly.py", "--seconds", "2", "--repeat", "1")
    rtfs = re.findall(rf"^hover\.yaml \[pid\]: fly loop real-time factor \((wall|CPU)\) best {NUM}×, median {NUM}× "
                      r"over 1 runs of 2 s$", out, re.M)
    assert [r[0] for r in rtfs] == ["wall", "CPU"], out
    for _, best, median in rtfs:
        _positive(float(best))
        assert float(best) == float(median)  # one run: its best is its median
    stages = dict((k.strip(), float(v)) for k, v in re.findall(rf"^    (.+?)\s+{NUM}$", out, re.M))
    for stage in ("physics (RK4 + rotors + ground + wind)", "sensor sampling (all sensors)", "controller step (pid)",
                  "estimator: IMU propagation", "allocation"):
        _positive(stages[stage])


def test_bench_campaign_on_a_short_small_campaign(tmp_path: Path) -> None:
    # small.yaml as shipped, its 15 s flights cut to 2 s; 1 sample per part: 4 flights per backend
    text = (ROOT / "mission/examples/campaigns/small.yaml").read_text()
    assert text.count("duration_s: 15.0") == 2
    short = tmp_path / "small.yaml"
    short.write_text(text.replace("duration_s: 15.0", "duration_s: 2.0"))
    # --no-ray: Ray's start-up alone is 10-20 s here; the Ray backend's rows are held equal to the
    # pool's by tests/quadsitl/campaign (a local Ray, and a `ray start` cluster)
    out = run_bench("bench/bench_campaign.py", str(short), "--n-samples", "1", "--workers", "2", "--no-ray")
    assert re.search(r": 4 flights, 2 cores; load average [\d.]+", out), out
    rows = re.findall(rf"^  (serial ×1|pool ×2|ray ×1|ray ×2)\s+{NUM} vehicle-s in\s+{NUM} s wall:\s+{NUM} vehicle-s/s(.*)$",
                      out, re.M)
    assert [r[0] for r in rows] == ["serial ×1", "pool ×2"], out
    for name, sim_s, wall_s, rate, rest in rows:
        assert float(sim_s) == pytest.approx(8.0)  # 4 flights of 2 s, on every backend
        _positive(float(wall_s), float(rate))
        if name != "serial ×1":
            assert rest.endswith("rows identical"), out  # the same rows as on one worker
    for label in ("pool ×2 vs serial ×1",):
        m = re.search(re.escape(label) + r":?\s+(\d+)%", out)
        assert m and int(m.group(1)) > 0, (label, out)


def test_bench_config_one_scenario() -> None:
    out = run_bench("bench/bench_config.py", "--repeat", "3", "mission/examples/hover.yaml")
    m = re.search(rf"^\| hover \| {NUM} \| {NUM} \| {NUM} \| {NUM} \|$", out, re.M)
    assert m, out
    _positive(*(float(v) for v in m.groups()))


def test_bench_planning_quick_with_the_daemon() -> None:
    out = run_bench("bench/bench_planning.py", "--quick", "--daemon", "--instance", "74")
    plans = re.findall(rf"^plan_mission, (\d+) random waypoints: {NUM} s CPU \((\d+) pieces, (\d+) s of flight\)$", out, re.M)
    assert [p[0] for p in plans] == ["20", "50"], out
    for _, cpu, pieces, flight in plans:
        assert float(cpu) >= 0 and int(pieces) >= 1 and int(flight) > 0
    quiet = re.search(rf"^quiet 1.5 s: heartbeat gap {NUM} s, deadline misses (\d+), max lateness (\d+) ms$", out, re.M)
    assert quiet and float(quiet.group(1)) > 0, out
    up = re.search(rf"^50-item upload \(ACK (\d+) after {NUM} s, {NUM} s of it after the last item\), planning, start, "
                   rf"1 s of flight: heartbeat gap {NUM} s, deadline misses (\d+), max lateness (\d+) ms$", out, re.M)
    assert up, out
    assert int(up.group(1)) == 0  # MAV_MISSION_ACCEPTED
    assert float(up.group(2)) >= float(up.group(3)) >= 0 and float(up.group(4)) > 0


def test_bench_logging_short() -> None:
    out = run_bench("bench/bench_logging.py", "--duration", "1", "--repeats", "1")
    m = re.search(rf"^scenario tfl-paper, 1 s simulated, logging at 50 Hz, best of 1 \(round-robin\); \.rrd {NUM} MB$", out, re.M)
    assert m and float(m.group(1)) > 0, out
    variants = re.findall(rf"^(none|rrd|series|rrd\+series)\s+RTF wall\s+{NUM}×\s+RTF cpu\s+{NUM}×\s+"
                          rf"inside observers\+close\s+{NUM} ms \(\s*{NUM} % of wall\)$", out, re.M)
    assert [v[0] for v in variants] == ["none", "rrd", "series", "rrd+series"], out
    for name, wall, cpu, inside, _ in variants:
        _positive(float(wall), float(cpu))
        assert (float(inside) > 0) == (name != "none")  # only the recorders spend time in observers
    ratios = re.findall(rf"^ratio RTF\((rrd|series|rrd\+series)\)/RTF\(none\): wall {NUM} .*cpu {NUM} ", out, re.M)
    assert len(ratios) == 3, out
    by_name = {v[0]: v for v in variants}
    for name, wall_ratio, _ in ratios:  # the ratio printed is the one of the two figures above it
        expect = float(by_name[name][1]) / float(by_name["none"][1])
        assert float(wall_ratio) == pytest.approx(expect, rel=0.02, abs=0.002)


def test_bench_gpi_quick() -> None:
    out = run_bench("bench/bench_gpi.py", "--quick", "--duration", "15")
    assert "each flight cut to 15 s" in out, out
    rows = dict((k.strip(), (float(rms), float(mx), crashed)) for k, rms, mx, crashed in
                re.findall(rf"^(GPI \(defaults\)|GPI, no inner rate loop \(ablation\)|GPI, filtered position \(ablation\)|"
                           rf"PID \(defaults\))\s+{NUM}\s+{NUM}\s+(True|False)$", out, re.M))
    assert len(rows) == 4, out
    for rms, mx, crashed in rows.values():
        assert crashed == "False" and 0 < rms <= mx, out
    ratio = re.search(rf"^ratio GPI / PID RMS: {NUM}", out, re.M)
    assert ratio and float(ratio.group(1)) == pytest.approx(rows["GPI (defaults)"][0] / rows["PID (defaults)"][0], rel=0.01)
    clean = re.search(rf"^clean helix \(.*\), GPI RMS: {NUM} m$", out, re.M)
    assert clean and 0 <= float(clean.group(1)) < rows["GPI (defaults)"][0], out
    cost = re.search(rf"^µs per controller step call \(this machine; GPI readable, PID compiled\): GPI {NUM}  PID {NUM}$", out, re.M)
    assert cost, out
    _positive(float(cost.group(1)), float(cost.group(2)))


def test_gps_loop_response_prints_both_loops() -> None:
    out = run_bench("bench/gps_loop_response.py", "--real", "2")
    rows = {}
    for label, figures in re.findall(r"^(pid|gpi ω.*?ρ 2\.0 r \S+)\s+((?:\d+\.\d+\s+){11})\| band", out, re.M):
        rows[label.split()[0]] = [float(x) for x in figures.split()]
    assert set(rows) == {"pid", "gpi"}, out
    for t in rows.values():  # integral action: the estimate's slowest error reaches the vehicle whole
        assert t[0] == pytest.approx(1.0, abs=0.01) and max(t) > 1.0, out
    # the designed loop is stable with the rotors' lag in it (the slowest pole's real part < 0)
    worst = re.search(r"slowest-decaying pole with the lag \(?(-?[\d.]+)", out)
    assert worst and float(worst.group(1)) < 0.0, out
    # the attitude mode (rate loop, k₃ and the rotors' lag) is better damped with the gps
    # preset's rate loop at 15 rad/s than at the default's 25 (38 ms rotors, real pole at 2ω)
    zeta = {}
    for rate in ("15", "25"):
        out = run_bench("bench/gps_loop_response.py", "--tau", "0.038", "--real", "2", "--rate-loop", rate)
        m = re.search(r"least damped .*?\(ζ (-?[\d.]+), ([\d.]+) Hz\)", out)
        assert m and 3.0 < float(m.group(2)) < 6.0, out
        zeta[rate] = float(m.group(1))
    assert zeta["25"] < 0.11 and zeta["15"] > 0.12, zeta


def test_bench_tfl_short() -> None:
    out = run_bench("bench/bench_tfl.py", "100", "--seconds", "1")
    steps = re.findall(rf"^  (paper quartic|circle|closed spline)\s+step\s+{NUM}\s+step_wrench\s+{NUM}\s+projection\s+{NUM}\s+outputs\+D\s+{NUM}$",
                       out, re.M)
    assert [s[0] for s in steps] == ["paper quartic", "circle", "closed spline"] * 2, out  # compiled, then Python
    for _, *figures in steps:
        _positive(*(float(x) for x in figures))
    flights = re.findall(rf"^  (\S+)\s+(tfl|pid)\s+{NUM}×\s+\(crashed: (True|False)\)$", out, re.M)
    assert [f[1] for f in flights] == ["tfl", "pid"] * 4, out  # the three TFL examples and RotorPy's circle
    for _, _, rtf, crashed in flights:
        _positive(float(rtf))
        assert crashed == "False"


def test_bench_daemon_short() -> None:
    out = run_bench("bench/bench_daemon.py", "--speeds", "max", "--seconds", "1", "--items", "20", "--laps", "1",
                    "--instance", "75")
    rows = re.findall(rf"^  (hovering at {NUM} m|flying 4 waypoints): real-time factor {NUM} wall, {NUM} CPU "
                      rf"\(over {NUM} s simulated\), {NUM} messages/wall s, {NUM} messages/simulated s$", out, re.M)
    assert len(rows) == 2, out
    for row in rows:
        _positive(*map(float, row[2:]))
        assert 50 < float(row[-1]) < 90  # the default streams, ~70 per simulated second at any speed
    assert re.search(rf"^  20-item mission upload {NUM} s$", out, re.M), out
    assert re.search(r"^  daemon: stopped at t=", out, re.M), out


def test_bench_telemetry_short() -> None:
    out = run_bench("bench/bench_telemetry.py", "--seconds", "5", "--instance", "76")
    assert re.search(r"frames of both paths identical: True$", out, re.M), out
    costs = re.findall(rf"^  (.+?):\s+{NUM} ms CPU per simulated s", out, re.M)
    assert len(costs) == 4, out
    _positive(*(float(c[1]) for c in costs))


def test_bench_clock_short() -> None:
    # measured from 1 s after the take-off (the bench waits 8 s, until it hovers): the offset of
    # time_boot_ms does not depend on the flight phase, and the short form only shows it runs
    out = run_bench("bench/bench_clock.py", "--seconds", "3", "--settle", "1", "--instance", "77")
    n = re.search(rf"^--speed 1, from 1 s after the take-off, (\d+) ATTITUDE over {NUM} s", out, re.M)
    assert n and 40 <= int(n.group(1)) <= 80, out  # 20 Hz for 3 s of the client's clock
    dev = re.search(rf"p50 {NUM} ms, p99 {NUM} ms, max {NUM} ms$", out, re.M)
    assert dev and 0 <= float(dev.group(1)) <= float(dev.group(2)) <= float(dev.group(3)), out
    assert re.search(rf"^  drift: {NUM} ms per minute", out, re.M), out


def test_bench_default_cpu_quick() -> None:
    out = run_bench("bench/bench_default_cpu.py", "--quick")
    rows = re.findall(rf"^(.+): pid \(QS_CTRL 0\) {NUM} ms CPU per simulated s, defaults \(paper\) {NUM} ms, "
                      rf"ratio {NUM}$", out, re.M)
    assert [r[0] for r in rows] == ["commander moves"], out
    for _, pid_ms, paper_ms, ratio in rows:
        _positive(float(pid_ms), float(paper_ms))
        assert float(ratio) == pytest.approx(float(paper_ms) / float(pid_ms), abs=0.01)


def test_error_budget_splits_the_squared_error_by_window(tmp_path: Path) -> None:
    # a campaign directory of one sample, flown by the PID and GPI: gpi-helix.yaml cut to 4 s,
    # scored from 1 s, in a 3 m/s wind, with a position dropout 2.0-2.3 s (its window runs to 3.8 s)
    scenario = yaml.safe_load((ROOT / "mission/examples/gpi-helix.yaml").read_text())
    scenario.update(duration_s=4.0, metrics_after_s=1.0, wind={"steady_ned_m_s": [3.0, 0.0, 0.0]}, faults=[
        {"kind": "sensor_dropout", "sensor": "position", "start_s": 2.0, "end_s": 2.3}])
    rows = [{"row": i, "part": "p", "sample": 0, "controller": c, "reference.family": "helix",
             "scenario_yaml": yaml.safe_dump({**scenario, "controller": c})} for i, c in enumerate(("pid", "gpi"))]
    (tmp_path / "rows.jsonl").write_text("".join(json.dumps(r) + "\n" for r in rows))
    out = run_bench("bench/error_budget.py", str(tmp_path), "--part", "p")
    m = re.search(rf"^\s+0\s+1 helix\s+{NUM}\s+{NUM}\s+{NUM}\s+{NUM}\s+{NUM}$", out, re.M)
    assert m, out
    rms = {"pid": float(m.group(1)), "gpi": float(m.group(2))}
    excess = [float(x) for x in m.group(3, 4, 5)]
    totals = re.findall(rf"^  (engage|dropout|rest)\s+{NUM} →\s+{NUM}$", out, re.M)
    assert [t[0] for t in totals] == ["engage", "dropout", "rest"], out
    for (_, pid, gpi), ex in zip(totals, excess):
        assert float(pid) > 0.0 and float(gpi) > 0.0, out  # each window has scored time, and an error
        assert float(gpi) - float(pid) == pytest.approx(ex, abs=2e-5), out
    # the windows partition the 3 s scored: their sum is the RMS² × 3 s (50 Hz samples)
    for i, c in enumerate(("pid", "gpi")):
        assert sum(float(t[1 + i]) for t in totals) == pytest.approx(rms[c] ** 2 * 3.0, rel=0.05), out


def test_bench_build_short() -> None:
    # three sampled airframes (different mass, inertia, arm, rotor lags) share one plant kernel
    out = run_bench("bench/bench_build.py", "--n-samples", "3")
    builds = re.findall(rf"^  trajectories-mocap sample (\d+): build {NUM} s CPU$", out, re.M)
    assert [int(s) for s, _ in builds] == [0, 1, 2], out
    assert all(float(c) >= 0.0 for _, c in builds), out  # (a loaded kernel may build in 0.00 s)
    m = re.search(rf"^3 never-flown vehicles: build median {NUM} s CPU, max {NUM} s; plant-kernel sources in the cache: (\d+)$",
                  out, re.M)
    assert m and float(m.group(1)) <= float(m.group(2)), out
    assert int(m.group(3)) == 1, out  # one per airframe structure, not one per airframe
