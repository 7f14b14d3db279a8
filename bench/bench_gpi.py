"""GPI vs the baseline cascaded PID on the disturbed helix, and the cost of one GPI step.

    python bench/bench_gpi.py            # full: PID tuning grid, ~2 min on 2 cores
    python bench/bench_gpi.py --quick    # PID defaults only
    python bench/bench_gpi.py --quick --duration 15   # what the test runs: each flight cut to 15 s

Prints a table: RMS position error (true state, from 5 s into the helix) for GPI and for the
PID on the same scenario file and seed (`mission/examples/gpi-helix-disturbed.yaml`), their
ratio, and µs per controller ``step`` call on this machine (noisy, shared cores): GPI's
``step`` is its readable Python step, the PID's runs its compiled kernel; the compiled GPI
step the stack flies (``step_wrench``) is in ``bench/bench_kernels.py``. The PID is flown with its defaults, over a grid of stiffer position / velocity
gains, stiffer attitude / rate gains around the best of those, and two passes of a
coordinate search (each gain × 1.5 and × 0.67); the best PID is what the ratio uses — the
baseline is never detuned to make the GPI look better.
"""

from __future__ import annotations

import argparse
import dataclasses
import itertools
import math
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DISTURBED = ROOT / "mission" / "examples" / "gpi-helix-disturbed.yaml"
CLEAN = ROOT / "mission" / "examples" / "gpi-helix.yaml"


def fly_one(args: tuple) -> dict:
    """``(path, controller, profile, seed[, duration_s])``: one flight's figures."""
    from quadsitl.runtime.flight import build_flight, fly
    from quadsitl.scenario import load_scenario

    path, controller, profile, seed, *cut = args
    sc = load_scenario(path)
    sc = dataclasses.replace(sc, controller=controller, controller_profile=profile)
    if cut and cut[0] is not None:
        sc = dataclasses.replace(sc, duration_s=min(sc.duration_s, cut[0]))
    m = fly(build_flight(sc, seed=seed))
    return {"controller": controller, "profile": profile, "rms": m["rms_pos_err_m"],
            "max": m["max_pos_err_m"], "crashed": m["crashed"]}


def step_cost_us(name: str, n: int = 20000) -> float:
    """Mean wall time of ``step`` on a helix reference with a live-looking estimate."""
    from firmware_sim.profile import load_vehicle_profile
    from firmware_sim.rotations import quat_from_euler
    from mission.trajectory_specs import trajectory_from_spec
    from quadsitl.control.registry import make_controller
    from quadsitl.estimation.estimate import StateEstimate
    from quadsitl.runtime.vehicle_model import vehicle_model_from_profile

    model = vehicle_model_from_profile(load_vehicle_profile("iris"))
    ctrl = make_controller(name, model, {}, 0.002)
    traj = trajectory_from_spec({"kind": "helix", "center_ned_m": [0, 0, -2], "radius_m": 2.0,
                                 "climb_m_s": 0.3, "omega_rad_s": 0.5, "yaw": "heading"})
    ests, refs = [], []
    for k in range(200):
        t = 5.0 + 0.002 * k
        r = traj.sample(t)
        p = (r.pos_ned_m[0] + 0.003 * math.sin(7 * t), r.pos_ned_m[1], r.pos_ned_m[2])
        q = quat_from_euler(0.02 * math.sin(3 * t), -0.03, r.yaw_rad)
        ests.append(StateEstimate(
            t_us=round(t * 1e6), pos_ned_m=p, vel_ned_m_s=r.vel_ned_m_s, q_ned_frd=q,
            rate_frd_rad_s=(0.01, -0.02, 0.5), yaw_rad=r.yaw_rad, pos_meas_ned_m=p,
            pos_meas_t_us=round(t * 1e6) - 10_000, heading_meas_rad=r.yaw_rad,
            attitude_valid=True, position_valid=True,
        ))
        refs.append(r)
    ctrl.engage(ests[0].t_us, ests[0], model.weight_n)
    for e, r in zip(ests, refs):
        ctrl.step(e.t_us, e, r)
    t0 = time.perf_counter()
    for i in range(n):
        e = ests[i % 200]
        ctrl.step(e.t_us, e, refs[i % 200])
    return (time.perf_counter() - t0) / n * 1e6


def pid_grid(quick: bool) -> list[dict]:
    """Stage 1: position P × velocity P × velocity I, all at or above the defaults."""
    if quick:
        return [{}]
    grid: list[dict] = [{}]
    for pos_p, vel_p, vel_i in itertools.product((2.0, 3.0, 4.0, 5.0), (4.0, 6.0, 8.0, 10.0), (2.0, 4.0)):
        grid.append({"pos_p_xy": pos_p, "pos_p_z": pos_p, "vel_p_xy": vel_p, "vel_i_xy": vel_i})
    return grid


def pid_refine(best: dict) -> list[dict]:
    """Stage 2: the stage-1 best with stiffer attitude and rate loops."""
    out = []
    for att_p, rate_p in itertools.product((7.0, 10.0, 14.0), (18.0, 25.0)):
        if (att_p, rate_p) != (7.0, 18.0):
            out.append(dict(best, att_p_roll=att_p, att_p_pitch=att_p, rate_p_rp=rate_p))
    return out


_SEARCH_KEYS = ("pos_p_xy", "vel_p_xy", "vel_i_xy", "vel_d_xy", "att_p_roll", "rate_p_rp", "rate_d_rp")
_PID_DEFAULTS = {"pos_p_xy": 1.0, "vel_p_xy": 2.4, "vel_i_xy": 0.8, "vel_d_xy": 0.15,
                 "att_p_roll": 7.0, "rate_p_rp": 18.0, "rate_d_rp": 0.25}


def _coordinate_candidates(best: dict) -> list[dict]:
    """Stage 3: each gain of the best so far × 1.5 and × 0.67 (roll and pitch kept equal,
    z position gain following the horizontal one)."""
    out = []
    for key in _SEARCH_KEYS:
        base = best.get(key, _PID_DEFAULTS[key])
        for f in (1.5, 0.67):
            cand = dict(best)
            cand[key] = round(base * f, 4)
            if key == "pos_p_xy":
                cand["pos_p_z"] = cand[key]
            if key == "att_p_roll":
                cand["att_p_pitch"] = cand[key]
            out.append(cand)
    return out


def main(argv: list[str] | None = None) -> int:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--quick", action="store_true", help="PID defaults only (no tuning grid)")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--seeds", default="", help="also fly GPI and the best PID on these seeds (e.g. 2,3,4)")
    ap.add_argument("--duration", type=float, default=None, metavar="S", help="cut each flight to S simulated seconds")
    args = ap.parse_args(argv)

    def cut(jobs: list[tuple]) -> list[tuple]:
        return [(*j, args.duration) for j in jobs]

    jobs = [(str(DISTURBED), "gpi", {}, args.seed), (str(CLEAN), "gpi", {}, args.seed),
            (str(DISTURBED), "gpi", {"position_feedback": "filtered"}, args.seed),
            (str(DISTURBED), "gpi", {"rate_loop_rad_s": 0.0}, args.seed)]
    jobs += [(str(DISTURBED), "pid", prof, args.seed) for prof in pid_grid(args.quick)]
    with ProcessPoolExecutor(max_workers=args.jobs) as pool:
        results = list(pool.map(fly_one, cut(jobs)))
        gpi, gpi_clean, gpi_filt, gpi_plain = results[:4]
        pids = results[4:]

        def best_of(rs: list[dict]) -> dict:
            ok = [p for p in rs if not p["crashed"] and p["rms"] is not None and math.isfinite(p["rms"])]
            return min(ok, key=lambda p: p["rms"]) if ok else rs[0]

        if not args.quick:
            pids += list(pool.map(fly_one, cut([(str(DISTURBED), "pid", prof, args.seed)
                                                    for prof in pid_refine(best_of(pids)["profile"])])))
            for _ in range(2):  # coordinate search from the best so far
                cands = _coordinate_candidates(best_of(pids)["profile"])
                pids += list(pool.map(fly_one, cut([(str(DISTURBED), "pid", prof, args.seed) for prof in cands])))
        best = best_of(pids)
        seeds = [int(x) for x in args.seeds.split(",") if x.strip()]
        per_seed = list(pool.map(fly_one, cut([(str(DISTURBED), c, p, sd) for sd in seeds
                                               for c, p in (("gpi", {}), ("pid", best["profile"]))])))
    default = pids[0]

    cut_note = f", each flight cut to {args.duration:g} s" if args.duration is not None else ""
    print(f"scenario: {DISTURBED.relative_to(ROOT)}  seed {args.seed}  (RMS from 5 s into the helix, true state{cut_note})")
    print(f"{'controller':<34} {'RMS [m]':>10} {'max [m]':>10}  crashed")
    rows = [("GPI (defaults)", gpi),
            ("GPI, no inner rate loop (ablation)", gpi_plain),
            ("GPI, filtered position (ablation)", gpi_filt),
            ("PID (defaults)", default)]
    if not args.quick:
        rows.append((f"PID (best of {len(pids)} tunings)", best))
    for label, r in rows:
        rms = float("nan") if r["rms"] is None else r["rms"]
        mx = float("nan") if r["max"] is None else r["max"]
        print(f"{label:<34} {rms:>10.4f} {mx:>10.4f}  {r['crashed']}")
    if not args.quick:
        print(f"  best PID profile: {best['profile']}")
    ratio = gpi["rms"] / best["rms"]
    print(f"ratio GPI / {'best ' if not args.quick else ''}PID RMS: {ratio:.3f}  (< 1: GPI better)")
    if seeds:
        print("other seeds (same scenario; PID: the best profile above):  seed  GPI RMS  PID RMS  ratio")
        for sd, g, p in zip(seeds, per_seed[0::2], per_seed[1::2]):
            print(f"{'':58}{sd:>4} {g['rms']:>8.4f} {p['rms']:>8.4f} {g['rms'] / p['rms']:>6.3f}")
    print(f"clean helix ({CLEAN.relative_to(ROOT)}), GPI RMS: {gpi_clean['rms']:.4f} m")
    print(f"µs per controller step call (this machine; GPI readable, PID compiled): GPI {step_cost_us('gpi'):.1f}  PID {step_cost_us('pid'):.1f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
