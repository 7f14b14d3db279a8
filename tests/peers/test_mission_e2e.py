"""Missions end to end over loopback against ``quadsitl up`` (instances 40–43, --speed 8).

- MAVSDK-Python's MissionRaw imports a ``.plan`` written by ``quadsitl mission convert
  --global`` and uploads it; our client downloads exactly the items we wrote.
- ``quadsitl mission upload FILE`` + ``quadsitl mission start`` fly the TFL paper's scenario
  and the closed spline loop with TFL, and the waypoint square with GPI (gps preset, with
  the airframe's drag fed forward);
  every item flown is reached (MISSION_ITEM_REACHED), the mission completes (MISSION_CURRENT
  mission_state COMPLETE), and the tracking error the vehicle reports (NAMED_VALUE_FLOAT
  TRK_ERR) stays under 0.3 m while the path or the waypoint legs are flown, with the profile's
  default sensor noise.
"""

from __future__ import annotations

import asyncio
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as mav

from mission.client.udp import MavClient
from mission.formats import load_mission
from quadsitl.cli import main

from .daemon_proc import DaemonProcess

pytestmark = pytest.mark.peer
EXAMPLES = Path(__file__).resolve().parents[2] / "mission" / "examples" / "missions"
SPEED = "8"


async def _watch(port: int, wall_s: float, started: asyncio.Event) -> dict:
    """Follow a flight: items reached, max TRK_ERR per current item, completion, STATUSTEXTs."""
    out = {"reached": set(), "trk": {}, "complete": False, "texts": []}
    async with MavClient("127.0.0.1", port) as c:
        target = await c.wait_vehicle(10.0)
        loop = asyncio.get_running_loop()
        end, cur, in_control = loop.time() + wall_s, 0, False
        while loop.time() < end:
            try:
                m = await asyncio.wait_for(c._inbox.get(), 0.5)
            except TimeoutError:
                continue
            kind = m.get_type()
            if kind == "HEARTBEAT" and started.is_set() and not in_control:
                # `quadsitl mission start` armed it, started the mission and left: this ground
                # station takes control (the data-link-loss timer listens to the one that last
                # commanded) with a command that changes nothing (DO_CHANGE_SPEED, speed -1)
                c.send([mav.MAVLink_command_long_message(*target, mav.MAV_CMD_DO_CHANGE_SPEED, 0,
                                                         1.0, -1.0, -1.0, 0.0, 0.0, 0.0, 0.0)])
            elif kind == "COMMAND_ACK" and m.command == mav.MAV_CMD_DO_CHANGE_SPEED:
                in_control = m.result == mav.MAV_RESULT_ACCEPTED
            if kind == "MISSION_ITEM_REACHED":
                out["reached"].add(m.seq)
            elif kind == "MISSION_CURRENT":
                cur = m.seq
                if getattr(m, "mission_state", 0) == 5 and out["reached"]:
                    out["complete"] = True
                    break
            elif kind == "NAMED_VALUE_FLOAT" and m.name.rstrip("\x00") == "TRK_ERR":
                out["trk"][cur] = max(out["trk"].get(cur, 0.0), m.value)
            elif kind == "STATUSTEXT":
                out["texts"].append(m.text)
    return out


def _fly(instance: int, mission_file: Path, wall_s: float = 60.0) -> dict:
    with DaemonProcess(instance, speed=SPEED) as d:
        to = f"127.0.0.1:{d.api_port}"
        assert main(["mission", "upload", str(mission_file), "--to", to]) == 0

        async def run() -> dict:
            started = asyncio.Event()
            watch = asyncio.create_task(_watch(d.gcs_port, wall_s, started))
            await asyncio.sleep(1.0)
            rc = await asyncio.to_thread(main, ["mission", "start", "--to", to])
            assert rc == 0
            started.set()
            return await watch

        return asyncio.run(run())


def _path_items(mission_file: Path, commands: tuple[int, ...]) -> list[int]:
    return [it.seq for it in load_mission(mission_file).items if it.command in commands]


def test_mavsdk_missionraw_imports_our_plan_and_uploads_it(tmp_path):
    pytest.importorskip("mavsdk.asyncio")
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
        down = tmp_path / "down.yaml"
        assert main(["mission", "download", str(down), "--to", f"127.0.0.1:{d.api_port}"]) == 0
    assert [(i.command, i.frame, i.x, i.y) for i in imported] == [(o.command, o.frame, o.x, o.y) for o in ours]
    assert load_mission(down).items == ours  # what MAVSDK uploaded is what we wrote


def test_tfl_paper_scenario_flies_through_the_daemon():
    f = EXAMPLES / "tfl-paper.yaml"
    run = _fly(41, f)
    n = len(load_mission(f).items)
    assert run["complete"], run["texts"]
    # progress is the vehicle's: the speed profile turns back at s = 20 m, before the knots of
    # items 14-18, which are never passed and never reported (a WARNING each); item 13, at
    # s = 17.8 m, is passed only just (TFL tracks the speed and lags the nominal arc length)
    assert set(range(13)) | {n - 1} <= run["reached"] and not run["reached"] & set(range(14, n - 1)), run["reached"]
    assert sum("not reached" in t for t in run["texts"]) in (5, 6), run["texts"]
    path = _path_items(f, (82,))
    flown = {s: e for s, e in run["trk"].items() if s in path}
    assert flown and max(flown.values()) < 0.3, run["trk"]


def test_closed_spline_loop_flies_with_tfl():
    f = EXAMPLES / "spline-loop.yaml"
    run = _fly(42, f)
    assert run["complete"], run["texts"]
    path = _path_items(f, (82,))
    flown = {s: e for s, e in run["trk"].items() if s in path}
    assert flown and max(flown.values()) < 0.3, run["trk"]


def test_waypoint_square_flies_with_gpi_within_30_cm():
    f = EXAMPLES / "square.yaml"
    run = _fly(43, f)
    assert run["complete"], run["texts"]
    legs = _path_items(f, (16,))
    flown = {s: e for s, e in run["trk"].items() if s in legs}
    assert flown and max(flown.values()) < 0.3, run["trk"]
