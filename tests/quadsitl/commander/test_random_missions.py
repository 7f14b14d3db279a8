"""Random valid missions through the real planner: the commander never raises, and every
mission either finishes (all items announced, in order) or is refused with a reason.

The vehicle tracks perfectly (``test_commander.Perfect``), so only trajectory legs are drawn
(pid/gpi); TFL path pieces are flown by the real stack in the peer tests."""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim.profile import load_vehicle_profile
from mission.geo import geodetic_from_ned
from mission.mavlink_items import MissionItemError, item_from_wire
from quadsitl.commander.commander import Commander
from quadsitl.commander.state import MissionState
from quadsitl.params import ParamTable
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile

from .test_commander import HOME, Perfect

MODEL = vehicle_model_from_profile(load_vehicle_profile("iris"))


def _random_items(rng) -> list:
    items = []
    n = int(rng.integers(1, 7))
    for seq in range(n):
        # (no path circles: TFL's path references need a real vehicle, see test_mission_e2e)
        kind = rng.choice(["wp", "wp", "wp", "spline", "loiter", "speed", "yaw", "delay", "ctrl"])
        north, east = rng.uniform(-25, 25, size=2)
        lat, lon, _ = geodetic_from_ned((float(north), float(east), 0.0), HOME)
        x, y, z = round(lat * 1e7), round(lon * 1e7), float(rng.uniform(3, 15))
        p = [0.0, 0.0, 0.0, math.nan]
        frame, cmd = 6, 16
        if kind == "wp":
            p = [float(rng.choice([0.0, 0.5, 2.0])), 1.0, 0.0, math.nan]
        elif kind == "spline":
            cmd = 82
        elif kind == "loiter":
            cmd, p = 19, [float(rng.uniform(0, 3)), 0.0, 0.0, 0.0]
        elif kind == "speed":
            cmd, frame, p, x, y = 178, 2, [1.0, float(rng.uniform(1, 6)), -1.0, 0.0], 0, 0
        elif kind == "yaw":
            cmd, frame, p, x, y = 115, 2, [float(rng.uniform(0, 360)), 0.0, 0.0, 0.0], 0, 0
        elif kind == "delay":
            cmd, frame, p, x, y = 93, 2, [float(rng.uniform(0, 2)), -1.0, -1.0, -1.0], 0, 0
        elif kind == "circle":
            cmd, p = 31010, [float(rng.uniform(2, 6)), 1.0, 1.0, 0.0]
        elif kind == "ctrl":
            cmd, frame, p, x, y = 31013, 2, [float(rng.integers(0, 2)), 0.0, 0.0, 0.0], 0, 0
        try:
            items.append(item_from_wire(seq=seq, frame=frame, command=cmd, param1=p[0], param2=p[1], param3=p[2],
                                        param4=p[3], x=x, y=y, z=z, int_encoded=True))
        except MissionItemError:
            return items
    return items


@pytest.mark.parametrize("seed", range(8))
def test_random_mission_finishes_or_is_refused(seed):
    rng = np.random.default_rng(seed)
    items = _random_items(rng)
    if not items:
        pytest.skip("no valid item drawn")
    params = ParamTable()  # the default controller choice (USER_4 may switch)
    v = Perfect(Commander(params, HOME, model=MODEL))
    c = v.c
    c.set_mission(items, v.t)
    assert c.arm(v.t).ok and c.start_mission(v.t).ok
    reached, texts = [], []
    for _ in range(400):
        v.run(0.5)
        for e in c.drain_events():
            if hasattr(e, "seq"):
                reached.append(e.seq)
            else:
                texts.append(e.text)
        if c.mission_state is MissionState.COMPLETE or any("not flyable" in t or "failed" in t for t in texts):
            break
    assert not any("Guidance fault" in t or "planner failed" in t for t in texts), texts
    if c.mission_state is MissionState.COMPLETE:
        assert reached == sorted(reached) and reached[-1] == len(items) - 1, (reached, texts)
    else:
        assert any("not flyable" in t for t in texts), (c.mission_state, texts)
