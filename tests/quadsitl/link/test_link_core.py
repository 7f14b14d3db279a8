"""The sans-I/O link, both ends wired in memory: identity, commands, params, streams, bad input."""

from __future__ import annotations

import math
import struct

import pytest
from pymavlink.dialects.v20 import common as M

from quadsitl.commander.state import Mode
from quadsitl.link import convert

from .harness import HOME, Wire, of_type, rest_estimate


def test_heartbeat_is_px4_quadrotor_at_1hz_with_hold_custom_mode():
    w = Wire()
    w.advance(0.5)
    out = w.advance(5.0)
    hbs = of_type(out, "HEARTBEAT")
    assert len(hbs) == 5
    hb = hbs[0]
    assert (hb.type, hb.autopilot) == (M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_PX4)
    assert hb.custom_mode == 0x03040000  # AUTO.LOITER (Hold)
    assert hb.base_mode & M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    assert not hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED
    assert hbs[0].get_srcSystem() == 1 and hbs[0].get_srcComponent() == 1


def test_px4_mode_codec_round_trips_every_mode():
    for mode in Mode:
        cm = convert.px4_custom_mode(mode)
        assert convert.mode_from_px4((cm >> 16) & 0xFF, (cm >> 24) & 0xFF) is mode
    assert convert.px4_custom_mode(Mode.MISSION) == 0x04040000


def test_sys_status_reports_sensor_bus_health():
    w = Wire()
    from firmware_sim.bus import SensorId, SensorStatus

    w.vehicle.sensor_status = SensorStatus(present=frozenset(SensorId), healthy=frozenset(SensorId) - {SensorId.MAG})
    ss = of_type(w.advance(1.0), "SYS_STATUS")[-1]
    mag = M.MAV_SYS_STATUS_SENSOR_3D_MAG
    assert ss.onboard_control_sensors_present & mag and not ss.onboard_control_sensors_health & mag
    gyro = M.MAV_SYS_STATUS_SENSOR_3D_GYRO
    assert ss.onboard_control_sensors_health & gyro
    # an unhealthy sensor fails the pre-arm check
    assert not ss.onboard_control_sensors_health & M.MAV_SYS_STATUS_PREARM_CHECK


def _cmd(target_comp=1, command=M.MAV_CMD_COMPONENT_ARM_DISARM, *p):
    ps = list(p) + [math.nan] * (7 - len(p))
    return M.MAVLink_command_long_message(1, target_comp, command, 0, *ps)


def test_unknown_command_unsupported_and_ack_targets_sender():
    w = Wire()
    acks = of_type(w.send(_cmd(1, 31999)), "COMMAND_ACK")
    assert len(acks) == 1
    a = acks[0]
    assert (a.command, a.result) == (31999, M.MAV_RESULT_UNSUPPORTED)
    assert (a.target_system, a.target_component) == (255, 190)


def test_commands_to_component_0_are_accepted_and_others_ignored():
    w = Wire()
    assert of_type(w.send(_cmd(0, M.MAV_CMD_GET_HOME_POSITION)), "COMMAND_ACK")[0].result == M.MAV_RESULT_ACCEPTED
    assert of_type(w.advance(0.02), "HOME_POSITION")
    assert of_type(w.send(_cmd(42, M.MAV_CMD_GET_HOME_POSITION)), "COMMAND_ACK") == []


def test_arm_refused_with_reason_when_prearm_fails_then_accepted():
    from firmware_sim.bus import SensorId, SensorStatus

    w = Wire()
    w.vehicle.sensor_status = SensorStatus(present=frozenset(SensorId), healthy=frozenset(SensorId) - {SensorId.POSITION})
    w.update()
    out = w.send(_cmd(1, M.MAV_CMD_COMPONENT_ARM_DISARM, 1.0))
    assert of_type(out, "COMMAND_ACK")[0].result == M.MAV_RESULT_DENIED
    texts = [t.text for t in of_type(out, "STATUSTEXT")]
    assert any("position sensor unhealthy" in t for t in texts), texts
    assert not w.commander.armed
    w.vehicle.sensor_status = SensorStatus(present=frozenset(SensorId), healthy=frozenset(SensorId))
    w.update()
    assert of_type(w.send(_cmd(1, M.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)), "COMMAND_ACK")[0].result == M.MAV_RESULT_ACCEPTED
    hb = of_type(w.advance(1.0), "HEARTBEAT")[-1]
    assert hb.base_mode & M.MAV_MODE_FLAG_SAFETY_ARMED


def test_do_set_mode_px4_encoding_and_refusal_without_mission():
    w = Wire()
    out = w.send(_cmd(1, M.MAV_CMD_DO_SET_MODE, 1.0, 4.0, 4.0))  # Mission, no mission uploaded
    assert of_type(out, "COMMAND_ACK")[0].result == M.MAV_RESULT_DENIED
    assert any("mission" in t.text for t in of_type(out, "STATUSTEXT"))
    out = w.send(_cmd(1, M.MAV_CMD_DO_SET_MODE, 1.0, 4.0, 3.0))
    assert of_type(out, "COMMAND_ACK")[0].result == M.MAV_RESULT_ACCEPTED
    out = w.send(_cmd(1, M.MAV_CMD_DO_SET_MODE, 1.0, 9.0, 0.0))  # no such PX4 main mode
    assert of_type(out, "COMMAND_ACK")[0].result == M.MAV_RESULT_UNSUPPORTED


def test_set_message_interval_default_off_and_request_message():
    w = Wire()
    att = M.MAVLINK_MSG_ID_ATTITUDE
    w.send(_cmd(1, M.MAV_CMD_SET_MESSAGE_INTERVAL, att, 100_000.0))  # 10 Hz
    assert len(of_type(w.advance(0.99), "ATTITUDE")) == 10
    w.send(_cmd(1, M.MAV_CMD_SET_MESSAGE_INTERVAL, att, -1.0))
    assert of_type(w.advance(1.0), "ATTITUDE") == []
    w.send(_cmd(1, M.MAV_CMD_SET_MESSAGE_INTERVAL, att, 0.0))
    assert len(of_type(w.advance(0.99), "ATTITUDE")) == 20  # the default
    out = w.send(_cmd(1, M.MAV_CMD_REQUEST_MESSAGE, M.MAVLINK_MSG_ID_AUTOPILOT_VERSION))
    assert of_type(out, "COMMAND_ACK")[0].result == M.MAV_RESULT_ACCEPTED
    av = of_type(w.advance(0.02), "AUTOPILOT_VERSION")
    assert len(av) == 1
    caps = av[0].capabilities
    for bit in (M.MAV_PROTOCOL_CAPABILITY_MISSION_INT, M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
                M.MAV_PROTOCOL_CAPABILITY_MAVLINK2, M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE):
        assert caps & bit
    out = w.send(_cmd(1, M.MAV_CMD_REQUEST_MESSAGE, 9999))
    assert of_type(out, "COMMAND_ACK")[0].result == M.MAV_RESULT_UNSUPPORTED
    out = w.send(_cmd(1, M.MAV_CMD_SET_MESSAGE_INTERVAL, M.MAVLINK_MSG_ID_HEARTBEAT, -1.0))
    assert of_type(out, "COMMAND_ACK")[0].result == M.MAV_RESULT_DENIED  # proof of life stays
    out = w.send(_cmd(1, M.MAV_CMD_SET_MESSAGE_INTERVAL, att, 1e12))
    assert of_type(out, "COMMAND_ACK")[0].result == M.MAV_RESULT_DENIED  # beyond MESSAGE_INTERVAL


# --------------------------------------------------------------------------- params
def _param_name(m) -> str:
    return m.param_id if isinstance(m.param_id, str) else m.param_id.decode()


def test_param_list_is_complete_and_indexed():
    w = Wire()
    w.send(M.MAVLink_param_request_list_message(1, 1))
    vals = of_type(w.advance(1.0), "PARAM_VALUE")
    n = len(w.params)
    assert sorted(v.param_index for v in vals) == list(range(n))
    assert all(v.param_count == n for v in vals)
    names = {_param_name(v) for v in vals}
    assert {"MIS_TAKEOFF_ALT", "MPC_XY_CRUISE", "RTL_RETURN_ALT", "QS_CTRL", "COM_DL_LOSS_T"} <= names


def test_param_read_by_name_and_index_and_bytewise_ints():
    w = Wire()
    out = w.send(M.MAVLink_param_request_read_message(1, 1, b"QS_CTRL", -1))
    v = of_type(out, "PARAM_VALUE")[0]
    assert v.param_type == M.MAV_PARAM_TYPE_INT32
    assert struct.unpack("<i", struct.pack("<f", v.param_value))[0] == w.params.get_int("QS_CTRL")
    out = w.send(M.MAVLink_param_request_read_message(1, 1, b"", v.param_index))
    assert _param_name(of_type(out, "PARAM_VALUE")[0]) == "QS_CTRL"


def test_param_set_echo_range_and_nan_refused_value_kept():
    w = Wire()
    out = w.send(M.MAVLink_param_set_message(1, 1, b"MIS_TAKEOFF_ALT", 5.0, M.MAV_PARAM_TYPE_REAL32))
    assert of_type(out, "PARAM_VALUE")[0].param_value == pytest.approx(5.0)
    assert w.params.get("MIS_TAKEOFF_ALT") == 5.0
    for bad in (math.nan, 1e6):
        out = w.send(M.MAVLink_param_set_message(1, 1, b"MIS_TAKEOFF_ALT", bad, M.MAV_PARAM_TYPE_REAL32))
        assert of_type(out, "PARAM_VALUE")[0].param_value == pytest.approx(5.0)
        assert any("MIS_TAKEOFF_ALT" in t.text for t in of_type(out, "STATUSTEXT"))
    assert w.params.get("MIS_TAKEOFF_ALT") == 5.0
    two = struct.unpack("<f", struct.pack("<i", 2))[0]
    out = w.send(M.MAVLink_param_set_message(1, 1, b"QS_CTRL", two, M.MAV_PARAM_TYPE_INT32))
    assert w.params.get_int("QS_CTRL") == 2


# --------------------------------------------------------------------------- bad input
def test_garbage_bad_crc_truncated_unknown_foreign_counted_and_dropped():
    w = Wire()
    good = M.MAVLink_param_request_read_message(1, 1, b"QS_CTRL", -1).pack(w.client)
    w.send_raw(b"\x00\x01garbage\xff" * 3)
    bad = bytearray(good)
    bad[-1] ^= 0xFF
    w.send_raw(bytes(bad))
    w.send_raw(bytes(good[:-5]))
    foreign = M.MAVLink_param_request_read_message(7, 1, b"QS_CTRL", -1).pack(w.client)
    assert w.send_raw(bytes(foreign)) == []
    unknown = bytearray(good)
    # a frame with an id the dialect lacks: rebuild header with msgid 60000 (CRC unknown → counted)
    unknown[7:10] = (60000).to_bytes(3, "little")
    w.send_raw(bytes(unknown))
    s = w.link.stats
    assert s.garbage >= 1 and s.bad_crc >= 1 and s.truncated >= 1 and s.foreign == 1
    assert s.unknown + s.bad_crc >= 2
    # and a good message still works afterwards, in the same datagram as garbage
    out = w.send_raw(b"junk\x00\x01" + bytes(good))
    assert of_type(out, "PARAM_VALUE")
    assert of_type(w.advance(1.0), "HEARTBEAT")


# --------------------------------------------------------------------------- commands in flight
def _fly_up(w: Wire) -> None:
    assert of_type(w.send(_cmd(1, M.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)), "COMMAND_ACK")[0].result == M.MAV_RESULT_ACCEPTED


def _track(w: Wire, seconds: float) -> list:
    """Step with a perfectly tracking vehicle: the estimate is the commander's reference."""
    out = []
    for _ in range(int(seconds / 0.02)):
        p = w.commander.reference(w.t_us).pos_ned_m
        w.vehicle.on_ground = p[2] >= 0.0
        w.vehicle.estimate = rest_estimate(w.t_us, (p[0], p[1], min(p[2], 0.0)))
        w.t_us += 20_000
        w.vehicle.t_us = w.t_us
        w.commander.update(w.t_us, w.vehicle.estimate, w.vehicle.on_ground, w.vehicle.sensor_status, 15.0)
        out += w._take(w.link.tick(w.t_us))
    return out


def test_nav_takeoff_p7_is_amsl_and_command_int_reposition():
    w = Wire()
    _fly_up(w)
    out = w.send(_cmd(1, M.MAV_CMD_NAV_TAKEOFF, math.nan, 0, 0, math.nan, math.nan, math.nan, HOME.alt_amsl_m + 6.0))
    assert of_type(out, "COMMAND_ACK")[0].result == M.MAV_RESULT_ACCEPTED
    _track(w, 10.0)
    assert w.commander.reference(w.t_us).pos_ned_m[2] == pytest.approx(-6.0, abs=1e-6)
    hb = of_type(_track(w, 1.0), "HEARTBEAT")[-1]
    assert hb.custom_mode == convert.px4_custom_mode(Mode.HOLD)
    es = of_type(_track(w, 1.0), "EXTENDED_SYS_STATE")[-1]
    assert es.landed_state == M.MAV_LANDED_STATE_IN_AIR
    # DO_REPOSITION as COMMAND_INT: 10 m north of home, 8 m above home
    lat = HOME.lat_deg + 10.0 / 111_132.0
    msg = M.MAVLink_command_int_message(1, 1, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, M.MAV_CMD_DO_REPOSITION, 0, 0,
                                        -1.0, 1.0, 0.0, math.nan, int(lat * 1e7), int(HOME.lon_deg * 1e7), 8.0)
    assert of_type(w.send(msg), "COMMAND_ACK")[0].result == M.MAV_RESULT_ACCEPTED
    _track(w, 15.0)
    n, e, d = w.commander.reference(w.t_us).pos_ned_m
    assert (n, e, d) == pytest.approx((10.0, 0.0, -8.0), abs=0.05)
    # position target telemetry follows the reference (NED, LOCAL_NED frame)
    w.vehicle.target = w.commander.reference(w.t_us)
    pt = of_type(_track(w, 0.5), "POSITION_TARGET_LOCAL_NED")[-1]
    assert (pt.x, pt.y, pt.z) == pytest.approx((10.0, 0.0, -8.0), abs=0.05)


def test_global_position_int_round_trips_through_geodesy():
    from mission.geo import ned_from_geodetic

    w = Wire()
    w.vehicle.estimate = rest_estimate(0, (123.4, -56.7, -30.0))
    gp = of_type(w.advance(0.5), "GLOBAL_POSITION_INT")[-1]
    n, e, d = ned_from_geodetic(gp.lat * 1e-7, gp.lon * 1e-7, gp.alt * 1e-3, HOME)
    assert (n, e, d) == pytest.approx((123.4, -56.7, -30.0), abs=0.02)
    assert gp.relative_alt == 30000


def test_gcs_heartbeats_are_tracked_per_peer():
    w = Wire()
    w.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    w.advance(0.5)
    w.send(M.MAVLink_heartbeat_message(M.MAV_TYPE_GCS, M.MAV_AUTOPILOT_INVALID, 0, 0, 0, 3))
    peer = w.link.heartbeat.peers[(255, 190)]
    assert peer.count == 2 and peer.type == M.MAV_TYPE_GCS and peer.last_t_us == w.t_us
    assert w.commander.failsafe.gcs_t_us == w.t_us


def test_param_set_int_wire_type_on_a_real32_parameter_means_the_integer():
    w = Wire()
    seven = struct.unpack("<f", struct.pack("<i", 7))[0]
    out = w.send(M.MAVLink_param_set_message(1, 1, b"MIS_TAKEOFF_ALT", seven, M.MAV_PARAM_TYPE_INT32))
    assert w.params.get("MIS_TAKEOFF_ALT") == 7.0
    assert of_type(out, "PARAM_VALUE")[0].param_value == pytest.approx(7.0)
    out = w.send(M.MAVLink_param_set_message(1, 1, b"QS_CTRL", 1.5, M.MAV_PARAM_TYPE_REAL32))
    assert w.params.get_int("QS_CTRL") == 3  # not an integer: refused, the default (paper) kept
    assert "not an integer" in "".join(t.text for t in of_type(out, "STATUSTEXT"))  # chunked
