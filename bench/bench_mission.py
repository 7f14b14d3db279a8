"""Fly the example missions in-process, in lockstep, and print tracking figures.

    python bench/bench_mission.py [square|helix|tfl-paper|spline-loop|circle ...]
        [--no-wind] [--seed N] [--vehicle-from mission/examples/gpi-takeoff-helix.yaml]

Sim + estimator + controllers {pid, gpi, tfl} of the iris profile (its default sensor noise),
steady wind 2 m/s from the north-east unless --no-wind; setpoints from
``quadsitl.guidance.mission.plan_mission`` (take-off from the ground, as ``mission start``
does). Prints, per piece controller: the RMS/max position error against the trajectory
(GPI/PID) or the distance to the path (TFL), and the wall-clock time; and per mission item
(trajectory pieces) the largest distance from the reference to the *estimated* position,
which is what the daemon reports as NAMED_VALUE_FLOAT TRK_ERR. Parameters are the
daemon's defaults (QS_CTRL, MPC_XY_CRUISE, ...), as ``quadsitl mission validate`` uses.
"""

from __future__ import annotations

import argparse
import math
import time
from pathlib import Path

from firmware_sim.environment import WindConfig
from firmware_sim.profile import load_vehicle_profile
from firmware_sim.simulator import Simulator
from mission.formats import load_mission
from mission.geo import GeoPoint
from mission.paths import PathReference, project
from quadsitl.control.base import Setpoint
from quadsitl.control.registry import make_controller
from quadsitl.estimation.estimator import Estimator, EstimatorConfig
from quadsitl.guidance.mission import MissionParams, limits_from_model, plan_mission
from quadsitl.params import ParamTable
from quadsitl.runtime.embedded import EmbeddedSim, Rates
from quadsitl.runtime.stack import FlightStack
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile
from quadsitl.runtime.wiring import vehicle_controller_profile

EXAMPLES = Path(__file__).resolve().parents[1] / "mission" / "examples" / "missions"
HOME = GeoPoint(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)


class PlanSource:
    def __init__(self, plan) -> None:
        self.plan = plan

    def setpoint(self, t_us: int, est) -> Setpoint:
        ctrl, ref = self.plan.setpoint(t_us * 1e-6)
        return Setpoint(controller=ctrl, ref=ref)


def fly(name: str, *, wind: bool = True, seed: int = 1, profile: str = "iris", vehicle_from: str | None = None) -> dict:
    if vehicle_from:  # the vehicle of a scenario file, with its overrides (e.g. mocap fixes)
        from quadsitl.scenario import load_scenario

        vp = load_scenario(vehicle_from).vehicle
    else:
        vp = load_vehicle_profile(profile)
    model = vehicle_model_from_profile(vp)
    mission = load_mission(EXAMPLES / f"{name}.yaml")
    plan = plan_mission(mission.items, home=HOME, limits=limits_from_model(model),
                        params=MissionParams.from_params(ParamTable().get))
    w = WindConfig(steady_ned_m_s=(-1.41, -1.41, 0.0)) if wind else WindConfig()
    sim = Simulator(vp, wind=w, seed=seed, physics_hz=1000)
    est = Estimator(EstimatorConfig(), (0.0, 0.0, 0.0), 0.0)
    # the daemon's profiles for this vehicle's position sensor (GPI's gps preset on GPS)
    fix = vp.sensors.position_source
    ctrls = {c: make_controller(c, model, vehicle_controller_profile(ParamTable(), c, fix, model), 1.0 / 500.0)
             for c in ("pid", "gpi", "tfl")}
    es = EmbeddedSim(sim, FlightStack(model, est, ctrls), PlanSource(plan), Rates())
    stats: dict[str, list[float]] = {}
    trk: dict[int, float] = {}  # per mission item: max |ref − estimate| (the daemon's TRK_ERR)
    lam: dict[int, float] = {}

    def observe(e) -> None:
        t = e.t_us * 1e-6
        ctrl, ref = plan.setpoint(t)
        p = e.truth.pos_ned_m
        if isinstance(ref, PathReference):
            pr = project(ref.path, p, lam.get(id(ref.path)))
            lam[id(ref.path)] = pr.lam
            err = pr.dist_m
        else:
            err = math.dist(p, ref.pos_ned_m)
            seq = plan.current_seq(t)
            trk[seq] = max(trk.get(seq, 0.0), math.dist(e.estimate.pos_ned_m, ref.pos_ned_m))
        stats.setdefault(ctrl, []).append(err)

    es.add_observer(10_000, observe)
    t0 = time.perf_counter()
    es.run_until(round((plan.duration_s + 3.0) * 1e6))
    wall = time.perf_counter() - t0
    out = {"mission": name, "sim_s": round(plan.duration_s + 3.0, 1), "wall_s": round(wall, 1)}
    for c, errs in stats.items():
        out[c] = {"rms_m": round(math.sqrt(sum(x * x for x in errs) / len(errs)), 3), "max_m": round(max(errs), 3)}
    out["trk_err_max_m"] = {seq: round(v, 3) for seq, v in sorted(trk.items())}
    out["final_pos_ned_m"] = [round(v, 2) for v in es.truth.pos_ned_m]
    return out


def main() -> None:
    ap = argparse.ArgumentParser()
    ap.add_argument("missions", nargs="*", default=["square", "spline-loop", "tfl-paper"])
    ap.add_argument("--no-wind", action="store_true")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--vehicle-from", default=None, metavar="SCENARIO.yaml",
                    help="take the vehicle (and its sensor overrides) from a scenario file, e.g. "
                         "mission/examples/gpi-takeoff-helix.yaml for motion-capture position fixes")
    a = ap.parse_args()
    for m in a.missions:
        print(fly(m, wind=not a.no_wind, seed=a.seed, vehicle_from=a.vehicle_from), flush=True)


if __name__ == "__main__":
    main()
