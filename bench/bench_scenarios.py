"""Fly every example scenario in lockstep and print its accuracy metrics in one table.

    python bench/bench_scenarios.py [--controller NAME] [--seed N] [SCENARIO ...]

Default: every ``mission/examples/*.yaml`` scenario with its own controller. ``--controller``
flies them all with another one (the same flight, noise and seed), for comparisons.
"""

from __future__ import annotations

import argparse
from pathlib import Path

from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

ROOT = Path(__file__).resolve().parents[1]
COLUMNS = ("rms_pos_err_m", "max_pos_err_m", "final_pos_err_m", "rms_transverse_err_m",
           "rms_speed_err_m_s", "rms_yaw_err_rad", "real_time_factor")


def _fmt(v: object) -> str:
    if v is None:
        return "-"
    if isinstance(v, float):
        return f"{v:.4g}"
    return str(v)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*")
    ap.add_argument("--controller")
    ap.add_argument("--seed", type=int)
    args = ap.parse_args()
    paths = [Path(p) for p in args.scenarios] or sorted((ROOT / "mission/examples").glob("*.yaml"))
    print("| scenario | controller | seed | crashed | " + " | ".join(COLUMNS) + " |")
    print("|" + "---|" * (4 + len(COLUMNS)))
    for p in paths:
        try:
            sc = load_scenario(p)
        except Exception as exc:
            if "reference.kind" in str(exc) or "unknown key" in str(exc):
                continue
            raise
        m = fly(build_flight(sc, controller=args.controller, seed=args.seed))
        cells = [p.stem, m["controller"], str(m["seed"]), str(m["crashed"])]
        print("| " + " | ".join(cells + [_fmt(m.get(c)) for c in COLUMNS]) + " |", flush=True)


if __name__ == "__main__":
    main()
