"""Where in a flight a controller's error comes from, against the PID's on the same flight.

    python bench/error_budget.py CAMPAIGN_DIR --part trajectories-mocap [--family waypoints]
        [--samples 165 102 ...] [--controller gpi] [--limit 20]

Re-flies both controllers' rows of each chosen sample of a campaign run (``rows.jsonl``, the
scenario exactly as flown, so the flights are the rows' bit for bit) with a 50 Hz series, and
splits each one's squared true-position error over the scored time (from ``metrics_after_s``)
into three windows:

- ``engage``: the first 2 s scored (the engagement transient: a hover met in wind, a take-off);
- ``dropout``: the position dropout of the scenario's faults, from its start to 1.5 s after
  the fix returns (the dead-reckoning and the recovery);
- ``rest``: everything else (the slow tracking in wind, gusts, turbulence, the rotor fault).

Prints per flight the RMS of both and each window's excess of squared error (controller −
PID, m²·s: the window's share of the RMS difference), then the sums over the flights. Issue 11's
GPI on motion capture: which disturbance it rejects worse than the PID.
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np
import yaml

from quadsitl.campaign.results import campaign_source, load_rows
from quadsitl.campaign.runner import fly_scenario
from quadsitl.log.series import SeriesRecorder

ENGAGE_S = 2.0  # the engagement window, from the first scored instant
RECOVERY_S = 1.5  # the dropout window runs this long past the fix's return
WINDOWS = ("engage", "dropout", "rest")


def squared_error_by_window(scenario: dict, source: str) -> tuple[float, dict[str, float]]:
    """(RMS over the scored time, squared error integrated per window in m²·s) of one flight."""
    holder: dict[str, SeriesRecorder] = {}

    def attach(flight) -> None:
        holder["rec"] = SeriesRecorder(reference_horizon_s=None).attach(flight.es, 20_000)

    fly_scenario(scenario, source, attach=attach)
    s = holder["rec"].to_series()
    t = s.t_s
    assert s.pos_ned_m is not None and s.ref_pos_ned_m is not None
    e2 = np.sum((s.pos_ned_m - s.ref_pos_ned_m) ** 2, axis=1)
    dt = float(np.median(np.diff(t)))
    t0 = float(scenario.get("metrics_after_s", 0.0))
    scored = t >= t0
    engage = scored & (t < t0 + ENGAGE_S)
    drops = [f for f in scenario.get("faults", []) if f.get("kind") == "sensor_dropout" and f.get("sensor") == "position"]
    dropout = np.zeros_like(scored)
    for f in drops:
        dropout |= (t >= f["start_s"]) & (t < f["end_s"] + RECOVERY_S)
    dropout &= scored & ~engage
    rest = scored & ~engage & ~dropout
    parts = {"engage": engage, "dropout": dropout, "rest": rest}
    return float(np.sqrt(e2[scored].mean())), {k: float(e2[m].sum() * dt) for k, m in parts.items()}


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign_dir", type=Path)
    ap.add_argument("--part", required=True)
    ap.add_argument("--controller", default="gpi", help="compared with the part's pid rows")
    ap.add_argument("--family", help="only samples whose reference.family is this")
    ap.add_argument("--samples", type=int, nargs="*", help="only these samples")
    ap.add_argument("--limit", type=int, default=20, help="at most this many samples")
    a = ap.parse_args()
    rows, out_dir = load_rows(a.campaign_dir)
    source = campaign_source(out_dir)  # what the rows' relative names resolve beside, as replay's
    by = {(r["sample"], r["controller"]): r for r in rows if r["part"] == a.part}
    samples = sorted({s for s, c in by if c == a.controller and (s, "pid") in by})
    if a.family:
        samples = [s for s in samples if by[(s, a.controller)].get("reference.family") == a.family]
    if a.samples:
        samples = [s for s in samples if s in set(a.samples)]
    samples = samples[:a.limit]
    total = {c: dict.fromkeys(WINDOWS, 0.0) for c in ("pid", a.controller)}
    print(f"{'sample':>6} {'row':>5} {'family':14} {'pid RMS':>8} {a.controller + ' RMS':>8}   excess m²·s: "
          + " ".join(f"{w:>9}" for w in WINDOWS))
    for s in samples:
        rms, win = {}, {}
        for c in ("pid", a.controller):
            row = by[(s, c)]
            rms[c], win[c] = squared_error_by_window(yaml.safe_load(row["scenario_yaml"]), source)
            for w in WINDOWS:
                total[c][w] += win[c][w]
        fam = by[(s, a.controller)].get("reference.family") or "?"
        if by[(s, a.controller)].get("reference.takeoff"):
            fam += "+takeoff"
        print(f"{s:6d} {by[(s, a.controller)]['row']:5d} {fam:14} {rms['pid']:8.4f} {rms[a.controller]:8.4f}   "
              + " ".join(f"{win[a.controller][w] - win['pid'][w]:+9.5f}" for w in WINDOWS), flush=True)
    print(f"{len(samples)} flights, squared error integrated per window (m²·s), pid → {a.controller}:")
    for w in WINDOWS:
        print(f"  {w:8} {total['pid'][w]:9.5f} → {total[a.controller][w]:9.5f}")


if __name__ == "__main__":
    main()
