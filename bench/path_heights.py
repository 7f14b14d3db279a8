"""The lowest point of every path the envelope campaign flies, above the ground.

    python bench/path_heights.py [--n-samples 100]

Prints the four lowest paths and how many dip under 1 m (the generator keeps random splines
``MIN_PATH_HEIGHT_M`` above the ground; before it did, paths-gps samples 77 and 93 went below
it, and TFL's one envelope crash was sample 77). Circles and ellipses are flat, helices climb
from their altitude: only closed or finite curves are sampled.
"""

from __future__ import annotations

import argparse
import math
from pathlib import Path

from mission.paths import path_reference_from_spec
from quadsitl.campaign.generators import MIN_PATH_HEIGHT_M, _lowest_height_m
from quadsitl.campaign.sampler import flights
from quadsitl.campaign.spec import load_campaign

ENVELOPE = Path(__file__).resolve().parents[1] / "mission" / "examples" / "campaigns" / "envelope.yaml"


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--n-samples", type=int, default=100)
    a = ap.parse_args()
    camp = load_campaign(ENVELOPE, n_samples=a.n_samples, parts=["paths-mocap", "paths-gps"])
    low = []
    for t in flights(camp, validate=False):
        if t.controller != "tfl":
            continue
        path = path_reference_from_spec(t.scenario["reference"]).path
        if path.closed or math.isfinite(path.param_range[1]):
            low.append((_lowest_height_m(path), t.part, t.sample))
    low.sort()
    for h, part, sample in low[:4]:
        print(f"{part} sample {sample}: lowest point {h:.2f} m above the ground")
    print(f"{sum(h < MIN_PATH_HEIGHT_M for h, _, _ in low)} of {len(low)} paths under {MIN_PATH_HEIGHT_M} m")


if __name__ == "__main__":
    main()
