"""Missions end to end over loopback against ``quadsitl up`` (instances 40–43, --speed 10).

- MAVSDK-Python's MissionRaw imports a ``.plan`` written by ``quadsitl mission convert
  --global`` and uploads it; our client downloads exactly the items we wrote.
- ``quadsitl mission upload FILE`` + ``quadsitl mission start`` (the README's flow; ``start``
  stays, shows progress and keeps the link alive) fly the TFL paper's scenario
  and the closed spline loop with TFL, and the waypoint square with GPI (gps preset, with
  the airframe's drag fed forward);
  every item flown is reached (MISSION_ITEM_REACHED), the mission completes (MISSION_CURRENT
  mission_state COMPLETE), and the TRUE position (SIM_STATE, streamed on request to test
  peers) passes each knot or corner within a bound about 3x what is flown, with the profile's
  default sensor noise. The vehicle's own word (TRK_ERR: reference to estimate) is not used.
"""

from __future__ import annotations

import asyncio
import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mav

from mission.client.udp import MavClient
from mission.formats import load_mission
from mission.geo import GeoPoint, ned_from_geodetic
from quadsitl.cli import main
from quadsitl.guidance.mission import item_ned

from .daemon_proc import DaemonProcess

pytestmark = pytest.mark.peer
EXAMPLES = Path(__file__).resolve().parents[2] / "mission" / "examples" / "missions"
SPEED = "10"
# Bounds on the TRUE position's closest approach to each knot / corner, about 3x what is flown
# (measured on this branch with the profile's default sensor noise: 0.104, 0.130, 0.071 m).
# Before, these tests bounded the vehicle's own TRK_ERR (reference to estimate) at 0.3 m.
TFL_PAPER_KNOT_M = 0.3
SPLINE_LOOP_KNOT_M = 0.4
SQUARE_CORNER_M = 0.2


async def _watch(port: int, wall_s: float, started: asyncio.Event) -> dict:
    """Follow a flight: items reached, completion, STATUSTEXTs, and the TRUE track (SIM_STATE,
    the simulator's pose the daemon streams to test peers on request), as NED about home."""
    out = {"reached": set(), "complete": False, "texts": [], "track": [], "home": None}
    async with MavClient("127.0.0.1", port) as c:
        target = await c.wait_vehicle(10.0)
        # the truth at 50 Hz of simulated time (intervals are simulated time)
        c.send([mav.MAVLink_command_long_message(*target, mav.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                                 mav.MAVLINK_MSG_ID_SIM_STATE, 20_000, 0, 0, 0, 0, 0)])
        loop = asyncio.get_running_loop()
        end = loop.time() + wall_s
        while loop.time() < end:
            try:
                m = await asyncio.wait_for(c._inbox.get(), 0.5)
            except TimeoutError:
                continue
            kind = m.get_type()
            if kind == "HOME_POSITION" and out["home"] is None:
                out["home"] = GeoPoint(lat_deg=m.latitude * 1e-7, lon_deg=m.longitude * 1e-7,
                                       alt_amsl_m=m.altitude * 1e-3)
            elif kind == "SIM_STATE" and out["home"] is not None:
                # lat_int/lon_int: 1e-7° (about 1 cm); the float lat/lon are float32 (about 0.4 m)
                out["track"].append(ned_from_geodetic(m.lat_int * 1e-7, m.lon_int * 1e-7, m.alt, out["home"]))
            elif kind == "MISSION_ITEM_REACHED":
                out["reached"].add(m.seq)
            elif kind == "MISSION_CURRENT":
                if getattr(m, "mission_state", 0) == 5 and out["reached"]:
                    out["complete"] = True
                    break
            elif kind == "STATUSTEXT":
                out["texts"].append(m.text)
    return out


def _fly(instance: int, mission_file: Path, wall_s: float = 90.0) -> dict:
    """Upload and start with the README's commands; the watch's findings, and the daemon's
    output (``daemon_output``, complete once it has stopped)."""
    with DaemonProcess(instance, speed=SPEED) as d:
        to = f"127.0.0.1:{d.api_port}"
        assert main(["mission", "upload", str(mission_file), "--to", to]) == 0

        async def run() -> dict:
            started = asyncio.Event()
            watch = asyncio.create_task(_watch(d.gcs_port, wall_s, started))
            await asyncio.sleep(1.0)
            # `mission start` stays until the mission is complete, keeping the link alive
            rc = await asyncio.to_thread(main, ["mission", "start", "--to", to])
            assert rc == 0
            started.set()
            return await watch

        found = asyncio.run(run())
    return {**found, "daemon_output": d.output}


def _seg_dist(p, a, b) -> float:
    """Distance from point p to the segment a-b (the true track between two samples)."""
    ab = [y - x for x, y in zip(a, b)]
    ap = [y - x for x, y in zip(a, p)]
    n2 = sum(v * v for v in ab)
    u = 0.0 if n2 == 0.0 else max(0.0, min(1.0, sum(x * y for x, y in zip(ap, ab)) / n2))
    return math.dist(p, [x + u * v for x, v in zip(a, ab)])


def _closest_true_approach(run: dict, mission_file: Path, commands: tuple[int, ...]) -> dict[int, float]:
    """Per item of ``commands``: the closest the TRUE track came to the item's position."""
    track, home = run["track"], run["home"]
    assert home is not None and len(track) > 100, "no SIM_STATE track"
    out, cur = {}, (0.0, 0.0, 0.0)
    for it in load_mission(mission_file).items:
        cur = item_ned(it, home, cur)
        if it.command in commands:
            out[it.seq] = min(_seg_dist(cur, a, b) for a, b in zip(track, track[1:]))
    return out


def _path_items(mission_file: Path, commands: tuple[int, ...]) -> list[int]:
    return [it.seq for it in load_mission(mission_file).items if it.command in commands]


def test_mavsdk_missionraw_imports_our_plan_and_uploads_it(tmp_path):
    import mavsdk.asyncio  # noqa: F401 - the test extra installs it: a missing client fails
    plan = tmp_path / "square.plan"
    assert main(["mission", "convert", str(EXAMPLES / "square.yaml"), str(plan), "--global"]) == 0
    ours = load_mission(plan).items

    async def go(port: int) -> list:
        from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
        from mavsdk.asyncio.plugins.mission_raw import MissionRawAsync

        drone = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
        await drone.add_any_connection(f"udpout://127.0.0.1:{port}")
        system = await drone.first_autopilot(15.0)
        assert system is not None
        raw = MissionRawAsync(system)
        data = await asyncio.wait_for(raw.import_qgroundcontrol_mission(str(plan)), 10.0)
        await asyncio.wait_for(raw.upload_mission(data.mission_items), 20.0)
        return data.mission_items

    with DaemonProcess(40, speed=SPEED) as d:
        imported = asyncio.run(go(d.api_port))
        down = tmp_path / "out.plan"  # the README's `quadsitl mission download out.plan`
        assert main(["mission", "download", str(down), "--to", f"127.0.0.1:{d.api_port}"]) == 0
    assert [(i.command, i.frame, i.x, i.y) for i in imported] == [(o.command, o.frame, o.x, o.y) for o in ours]
    assert load_mission(down).items == ours  # what MAVSDK uploaded is what we wrote


def test_tfl_paper_scenario_flies_through_the_daemon(capsys):
    # Also the README's mission flow (it was tests/peers/test_cli_flow.py, which flew this same
    # mission a second time): `quadsitl mission start` stays, printing each item reached and the
    # progress, its heartbeats keeping the link alive until the mission is complete, so the
    # vehicle never declares the data link lost (it did ~10 s after a one-shot `start` left).
    f = EXAMPLES / "tfl-paper.yaml"
    run = _fly(41, f)
    out = capsys.readouterr().out  # what `mission upload` and `mission start` printed
    n = len(load_mission(f).items)
    assert "armed" in out and "mission started" in out and "mission complete" in out, out
    printed = {int(line.split()[1]) for line in out.splitlines() if line.startswith("item ") and line.endswith(" reached")}
    assert printed == run["reached"], (printed, run["reached"])  # start prints what the vehicle reports
    assert any(", mode mission" in line for line in out.splitlines()), out  # the once-a-second progress lines
    assert not any("Data link lost" in line for line in run["daemon_output"]), "".join(run["daemon_output"])
    assert run["complete"], run["texts"]
    # progress is the vehicle's: the speed profile turns back at s = 20 m, before the knots of
    # items 14-18, which are never passed and never reported (a WARNING each); item 13, at
    # s = 17.8 m, is passed only just (TFL tracks the speed and lags the nominal arc length)
    assert set(range(13)) | {n - 1} <= run["reached"] and not run["reached"] & set(range(14, n - 1)), run["reached"]
    assert sum("not reached" in t for t in run["texts"]) in (5, 6), run["texts"]
    near = _closest_true_approach(run, f, (82,))
    # the knots of the first 15 m (items 6-12) are passed in every run
    flown = {s: e for s, e in near.items() if s <= 12}
    assert len(flown) == 7 and max(flown.values()) < TFL_PAPER_KNOT_M, near


def test_closed_spline_loop_flies_with_tfl():
    f = EXAMPLES / "spline-loop.yaml"
    run = _fly(42, f)
    assert run["complete"], run["texts"]
    near = _closest_true_approach(run, f, (82,))
    assert near and max(near.values()) < SPLINE_LOOP_KNOT_M, near


def test_waypoint_square_flies_with_gpi_through_each_corner():
    f = EXAMPLES / "square.yaml"
    run = _fly(43, f)
    assert run["complete"], run["texts"]
    near = _closest_true_approach(run, f, (16,))
    assert len(near) == 4 and max(near.values()) < SQUARE_CORNER_M, near
