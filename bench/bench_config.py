"""Load time of scenario files: a fresh process's first load, and repeated loads.

    python bench/bench_config.py [--repeat N] [SCENARIO ...]

The first load in a fresh interpreter includes importing the loader (pydantic) and building
the validators, once per class; a repeated load is what a campaign pays per sample
(``scenario_from_mapping`` on an already-parsed mapping, and ``load_scenario`` with the YAML
parse). Default: the example scenarios hover, step, tfl-circle and gpi-helix-disturbed.
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
DEFAULT = ("hover.yaml", "step.yaml", "tfl-circle.yaml", "gpi-helix-disturbed.yaml")
_FIRST = """
import time
t0 = time.perf_counter()
from quadsitl.scenario import load_scenario
t1 = time.perf_counter()
load_scenario({path!r})
t2 = time.perf_counter()
print(t1 - t0, t2 - t1)
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("scenarios", nargs="*")
    ap.add_argument("--repeat", type=int, default=200)
    args = ap.parse_args()
    paths = [Path(p) for p in args.scenarios] or [ROOT / "mission/examples" / n for n in DEFAULT]

    import yaml

    from quadsitl.scenario import load_scenario, scenario_from_mapping

    print("| scenario | fresh process: import (ms) | first load (ms) | load_scenario (ms) | from mapping (ms) |")
    print("|---|---|---|---|---|")
    for p in paths:
        out = subprocess.run([sys.executable, "-c", _FIRST.format(path=str(p))], check=True,
                             capture_output=True, text=True, cwd=ROOT).stdout.split()
        imp_s, first_s = (float(v) for v in out)
        load_scenario(p)
        t0 = time.perf_counter()
        for _ in range(args.repeat):
            load_scenario(p)
        load_s = (time.perf_counter() - t0) / args.repeat
        data = yaml.safe_load(p.read_text())
        t0 = time.perf_counter()
        for _ in range(args.repeat):
            scenario_from_mapping(data, p)
        mapping_s = (time.perf_counter() - t0) / args.repeat
        print(f"| {p.stem} | {imp_s * 1e3:.0f} | {first_s * 1e3:.1f} | {load_s * 1e3:.2f} | {mapping_s * 1e3:.2f} |",
              flush=True)


if __name__ == "__main__":
    main()
