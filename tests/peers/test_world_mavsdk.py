"""MAVSDK-Python's Failure plugin against ``quadsitl up`` (instance 60, --speed 10), PX4-style.

With ``SYS_FAILURE_EN`` 0 the injection is refused (MAVSDK reads the parameter, as it does on
PX4, and answers DISABLED). With 1: in flight at 8 m, GPS off → GPS info reports no fix, the
vehicle leaves its mode for Land (the position-loss failsafe) with a STATUSTEXT, lands and
disarms; arming is then refused; ``ok`` restores the fix.
"""

from __future__ import annotations

import asyncio

import pytest

from .daemon_proc import DaemonProcess
from .mavsdk_util import connect, first

pytestmark = pytest.mark.peer
import mavsdk.asyncio  # noqa: E402,F401 - the test extra installs it: a missing client fails


async def _scenario(port: int) -> dict:
    from mavsdk.asyncio.plugins.action import ActionAsync
    from mavsdk.asyncio.plugins.failure import FailureAsync
    from mavsdk.asyncio.plugins.param import ParamAsync
    from mavsdk.asyncio.plugins.telemetry import TelemetryAsync
    from mavsdk.plugins.failure import FailureError, FailureResult, FailureType, FailureUnit
    from mavsdk.plugins.telemetry import FixType, FlightMode

    r: dict = {}
    drone, system = await connect(port)
    tel, action, param, failure = TelemetryAsync(system), ActionAsync(system), ParamAsync(system), FailureAsync(system)
    texts: list[str] = []

    async def collect_texts():
        async for st in tel.subscribe_status_text():
            texts.append(st.text)

    collector = asyncio.create_task(collect_texts())
    await first(tel.subscribe_health_all_ok(), bool, 30.0)

    # refused while SYS_FAILURE_EN is 0
    r["enabled_before"] = await asyncio.wait_for(param.get_param_int("SYS_FAILURE_EN"), 10.0)
    try:
        await asyncio.wait_for(failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0), 15.0)
        r["refused"] = None
    except FailureError as exc:
        r["refused"] = exc.result
    r["fix_after_refusal"] = (await first(tel.subscribe_gps_info(), lambda g: True, 10.0)).fix_type

    await asyncio.wait_for(param.set_param_int("SYS_FAILURE_EN", 1), 10.0)
    # the plugin reads SYS_FAILURE_EN when it starts (MAVSDK's FailureImpl::enable): a new one
    failure = FailureAsync(system)
    await asyncio.wait_for(action.set_takeoff_altitude(8.0), 10.0)
    await asyncio.wait_for(action.arm(), 10.0)
    await asyncio.wait_for(action.takeoff(), 10.0)
    await first(tel.subscribe_position(), lambda p: p.relative_altitude_m > 7.0, 60.0)
    await first(tel.subscribe_flight_mode(), lambda m: m == FlightMode.HOLD, 30.0)

    await asyncio.wait_for(failure.inject(FailureUnit.SENSOR_GPS, FailureType.OFF, 0), 15.0)
    r["fix_off"] = (await first(tel.subscribe_gps_info(), lambda g: g.fix_type == FixType.NO_FIX, 20.0)).fix_type
    r["mode"] = await first(tel.subscribe_flight_mode(), lambda m: m == FlightMode.LAND, 20.0)
    r["in_air_after"] = await first(tel.subscribe_in_air(), lambda v: not v, 60.0)
    r["armed_after"] = await first(tel.subscribe_armed(), lambda v: not v, 30.0)
    try:
        await asyncio.wait_for(action.arm(), 10.0)
        r["arm_without_gps"] = "accepted"
    except Exception as exc:  # noqa: BLE001 - ActionError: the arming check refused
        r["arm_without_gps"] = str(exc)

    await asyncio.wait_for(failure.inject(FailureUnit.SENSOR_GPS, FailureType.OK, 0), 15.0)
    r["fix_ok"] = (await first(tel.subscribe_gps_info(), lambda g: g.fix_type == FixType.FIX_3D, 20.0)).fix_type
    r["health_ok"] = await first(tel.subscribe_health_all_ok(), bool, 30.0)
    await asyncio.sleep(0.5)
    collector.cancel()
    try:
        await collector
    except asyncio.CancelledError:
        pass
    r["texts"] = list(texts)
    # plugins and the system before the Mavsdk instance (MAVSDK aborts on the other order)
    system._system.destroy()
    drone.destroy()
    r["FailureResult"] = FailureResult
    r["FixType"] = FixType
    return r


def test_mavsdk_failure_plugin_gps_off_in_flight(tmp_path):
    with DaemonProcess(60, "10", state_dir=tmp_path) as d:
        r = asyncio.run(asyncio.wait_for(_scenario(d.api_port), 240.0))
    FR, FT = r["FailureResult"], r["FixType"]
    assert r["enabled_before"] == 0
    assert r["refused"] == FR.DISABLED
    assert r["fix_after_refusal"] == FT.FIX_3D
    assert r["fix_off"] == FT.NO_FIX
    assert r["in_air_after"] is False and r["armed_after"] is False
    assert r["arm_without_gps"] != "accepted"
    assert r["fix_ok"] == FT.FIX_3D and r["health_ok"] is True
    assert any("Failure injected: gps off" in t for t in r["texts"])
    assert any("Position estimate lost" in t for t in r["texts"])
