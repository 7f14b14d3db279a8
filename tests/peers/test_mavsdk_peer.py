"""MAVSDK-Python 4.x against ``quadsitl up`` (instance 14, API port 14594, --speed 10).

Discover, all health flags, parameters read/written, a 4-waypoint mission uploaded, armed,
started and finished (``is_mission_finished``), every waypoint passed within 1 m, land,
disarm.
"""

from __future__ import annotations

import asyncio
import math

import pytest

from mission.geo import GeoPoint, ned_from_geodetic

from .daemon_proc import DaemonProcess
from .mavsdk_util import first

pytestmark = pytest.mark.peer

HOME = GeoPoint(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)
WAYPOINTS_NED = [(8.0, 0.0, -6.0), (8.0, 8.0, -6.0), (0.0, 8.0, -8.0), (0.0, 0.0, -6.0)]


def _geo(ned):
    from mission.geo import geodetic_from_ned

    lat, lon, _ = geodetic_from_ned((ned[0], ned[1], 0.0), HOME)
    return lat, lon, -ned[2]


async def _fly(port: int) -> dict:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.mission import MissionAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.mission import MissionItem, MissionPlan

    result: dict = {}
    drone = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    await drone.add_any_connection(f"udpout://127.0.0.1:{port}")
    system = await drone.first_autopilot(15.0)
    assert system is not None, "no autopilot discovered"
    tel, action, mission, param = TelemetryAsync(system), ActionAsync(system), MissionAsync(system), ParamAsync(system)

    result["health_all_ok"] = await first(tel.subscribe_health_all_ok(), bool, 20.0)
    h = await asyncio.wait_for(tel.health(), 5.0)
    result["health"] = h

    await asyncio.wait_for(param.set_param_float("MPC_XY_CRUISE", 4.0), 10.0)
    result["cruise"] = await asyncio.wait_for(param.get_param_float("MPC_XY_CRUISE"), 10.0)
    result["qs_ctrl"] = await asyncio.wait_for(param.get_param_int("QS_CTRL"), 10.0)
    await asyncio.wait_for(action.set_takeoff_altitude(4.0), 10.0)
    result["takeoff_alt"] = await asyncio.wait_for(action.get_takeoff_altitude(), 10.0)
    allp = await asyncio.wait_for(param.get_all_params(), 20.0)
    result["all_params"] = {p.name for p in allp.int_params} | {p.name for p in allp.float_params}

    items = []
    for ned in WAYPOINTS_NED:
        lat, lon, rel = _geo(ned)
        items.append(MissionItem(
            latitude_deg=lat, longitude_deg=lon, relative_altitude_m=rel, speed_m_s=4.0,
            is_fly_through=False, gimbal_pitch_deg=math.nan, gimbal_yaw_deg=math.nan,
            camera_action=MissionItem.CameraAction.NONE, loiter_time_s=math.nan,
            camera_photo_interval_s=math.nan, acceptance_radius_m=1.0, yaw_deg=math.nan,
            camera_photo_distance_m=math.nan, vehicle_action=MissionItem.VehicleAction.NONE,
        ))
    await asyncio.wait_for(mission.set_return_to_launch_after_mission(False), 5.0)
    await asyncio.wait_for(mission.upload_mission(MissionPlan(items)), 20.0)
    downloaded = await asyncio.wait_for(mission.download_mission(), 20.0)
    result["downloaded"] = len(downloaded.mission_items)

    best = [math.inf] * len(WAYPOINTS_NED)

    async def track():
        async for pos in tel.subscribe_position():
            ned = ned_from_geodetic(pos.latitude_deg, pos.longitude_deg, pos.absolute_altitude_m, HOME)
            for i, wp in enumerate(WAYPOINTS_NED):
                best[i] = min(best[i], math.dist(ned, wp))

    tracker = asyncio.create_task(track())
    await asyncio.wait_for(action.arm(), 10.0)
    await asyncio.wait_for(mission.start_mission(), 10.0)
    finished = False
    for _ in range(240):
        await asyncio.sleep(0.25)
        if await asyncio.wait_for(mission.is_mission_finished(), 5.0):
            finished = True
            break
    result["finished"] = finished
    result["best"] = list(best)
    await asyncio.wait_for(action.land(), 10.0)
    result["landed"] = await first(tel.subscribe_in_air(), lambda v: not v, 60.0) is False
    try:
        await asyncio.wait_for(action.disarm(), 10.0)
    except Exception as exc:  # noqa: BLE001 - already auto-disarmed after landing is fine
        result["disarm_error"] = str(exc)
    result["armed_after"] = await first(tel.subscribe_armed(), lambda v: not v, 20.0)
    tracker.cancel()
    return result


def test_mavsdk_mission_flight(tmp_path):
    with DaemonProcess(14, "10", state_dir=tmp_path) as d:
        r = asyncio.run(asyncio.wait_for(_fly(d.api_port), 150.0))
    assert r["health_all_ok"] is True
    h = r["health"]
    assert h.is_global_position_ok and h.is_local_position_ok and h.is_home_position_ok
    assert r["cruise"] == pytest.approx(4.0)
    assert r["qs_ctrl"] == 3  # the default: the paper controllers (README: "Which controller flies what")
    assert r["takeoff_alt"] == pytest.approx(4.0)
    from quadsitl.params import PARAMS

    assert r["all_params"] == {p.name for p in PARAMS}
    assert r["downloaded"] == 4
    assert r["finished"], r
    assert max(r["best"]) < 1.0, r["best"]
    assert r["landed"]
    assert r["armed_after"] is False


async def _actions(port: int) -> dict:
    from mavsdk.asyncio import ComponentType, Configuration, Mavsdk
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.offboard import OffboardAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.offboard import PositionNedYaw

    r: dict = {}
    drone = Mavsdk(Configuration.create_with_component_type(ComponentType.GROUND_STATION))
    await drone.add_any_connection(f"udpout://127.0.0.1:{port}")
    system = await drone.first_autopilot(15.0)
    tel, action, offboard = TelemetryAsync(system), ActionAsync(system), OffboardAsync(system)

    await first(tel.subscribe_health_all_ok(), bool, 20.0)
    await asyncio.wait_for(action.set_takeoff_altitude(3.0), 10.0)
    await asyncio.wait_for(action.set_return_to_launch_altitude(6.0), 10.0)
    await asyncio.wait_for(action.arm(), 10.0)
    await asyncio.wait_for(action.takeoff(), 10.0)
    pv = await first(tel.subscribe_position_velocity_ned(), lambda p: p.position.down_m < -2.9, 30.0)
    r["takeoff_down_m"] = pv.position.down_m
    await asyncio.sleep(1.0)
    # Take-off, offboard and the return are flown by the defaults (GPI), no parameter set
    await asyncio.wait_for(offboard.set_position_ned(PositionNedYaw(5.0, -4.0, -4.0, 90.0)), 5.0)
    await asyncio.wait_for(offboard.start(), 10.0)
    pv = await first(tel.subscribe_position_velocity_ned(),
                     lambda p: math.dist((p.position.north_m, p.position.east_m, p.position.down_m), (5.0, -4.0, -4.0)) < 0.3, 40.0)
    r["offboard_reached"] = True
    from mavsdk.plugins.telemetry import FlightMode

    r["flight_mode_offboard"] = int(await asyncio.wait_for(tel.flight_mode(), 5.0)) == int(FlightMode.OFFBOARD)
    await asyncio.wait_for(offboard.stop(), 10.0)
    await asyncio.wait_for(action.return_to_launch(), 10.0)
    r["landed"] = await first(tel.subscribe_in_air(), lambda v: not v, 90.0) is False
    r["disarmed"] = await first(tel.subscribe_armed(), lambda v: not v, 30.0) is False
    pv = await asyncio.wait_for(tel.position_velocity_ned(), 5.0)
    r["home_dist_m"] = math.hypot(pv.position.north_m, pv.position.east_m)
    return r


def test_mavsdk_takeoff_offboard_return_to_launch():
    with DaemonProcess(19, "10") as d:
        r = asyncio.run(asyncio.wait_for(_actions(d.api_port), 150.0))
    assert r["takeoff_down_m"] < -2.9
    assert r["offboard_reached"] and r["flight_mode_offboard"]
    assert r["landed"] and r["disarmed"]
    assert r["home_dist_m"] < 1.0
