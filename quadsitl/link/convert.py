"""Core state ↔ MAVLink messages: the only place that knows the wire encodings.

Latitudes/longitudes in degrees·1e7, altitudes in millimetres, speeds in cm/s, angles in
centidegrees, time_boot_ms = simulated milliseconds since boot; PX4 custom_mode
(``main << 16 | sub << 24``) for the commander's modes; integer parameters bytewise.
NED → WGS-84 through ``mission.geo`` (exact, via ECEF) about the daemon's ``--home``.
"""

from __future__ import annotations

import math
import struct
from typing import Protocol

from firmware_sim.bus import SensorId, SensorStatus
from firmware_sim.rotations import quat_to_euler
from mission.flat_reference import FlatReference
from mission.geo import GeoPoint, geodetic_from_ned, ned_from_geodetic
from quadsitl.commander.commander import Commander
from quadsitl.commander.offboard import OffboardTarget
from quadsitl.commander.state import Mode, Result
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.link.codec import M
from quadsitl.link.fastpack import Packed, packed
from quadsitl.params import ParamType

# --------------------------------------------------------------------------- modes
PX4_MAIN_POSCTL, PX4_MAIN_AUTO, PX4_MAIN_OFFBOARD = 3, 4, 6
PX4_SUB_TAKEOFF, PX4_SUB_LOITER, PX4_SUB_MISSION, PX4_SUB_RTL, PX4_SUB_LAND = 2, 3, 4, 5, 6

MODE_TO_PX4: dict[Mode, tuple[int, int]] = {
    Mode.HOLD: (PX4_MAIN_AUTO, PX4_SUB_LOITER),
    Mode.MISSION: (PX4_MAIN_AUTO, PX4_SUB_MISSION),
    Mode.TAKEOFF: (PX4_MAIN_AUTO, PX4_SUB_TAKEOFF),
    Mode.LAND: (PX4_MAIN_AUTO, PX4_SUB_LAND),
    Mode.RTL: (PX4_MAIN_AUTO, PX4_SUB_RTL),
    Mode.OFFBOARD: (PX4_MAIN_OFFBOARD, 0),
    Mode.POSITION: (PX4_MAIN_POSCTL, 0),
}
_PX4_TO_MODE = {v: k for k, v in MODE_TO_PX4.items()}


def px4_custom_mode(mode: Mode) -> int:
    main, sub = MODE_TO_PX4[mode]
    return (main << 16) | (sub << 24)


def mode_from_px4(main: int, sub: int) -> Mode | None:
    if main in (PX4_MAIN_OFFBOARD, PX4_MAIN_POSCTL):
        sub = 0
    return _PX4_TO_MODE.get((main, sub))


RESULT_TO_MAV = {
    Result.ACCEPTED: M.MAV_RESULT_ACCEPTED,
    Result.TEMPORARILY_REJECTED: M.MAV_RESULT_TEMPORARILY_REJECTED,
    Result.DENIED: M.MAV_RESULT_DENIED,
    Result.UNSUPPORTED: M.MAV_RESULT_UNSUPPORTED,
    Result.FAILED: M.MAV_RESULT_FAILED,
}


# --------------------------------------------------------------------------- params
def param_to_wire(value: float, ptype: ParamType) -> float:
    """Bytewise encoding: an INT32 travels as the float with the same four bytes."""
    if ptype is ParamType.INT32:
        return struct.unpack("<f", struct.pack("<i", int(value)))[0]
    return float(value)


_INT_WIRE_TYPES = frozenset({M.MAV_PARAM_TYPE_INT32, M.MAV_PARAM_TYPE_UINT32, M.MAV_PARAM_TYPE_INT16,
                             M.MAV_PARAM_TYPE_UINT16, M.MAV_PARAM_TYPE_INT8, M.MAV_PARAM_TYPE_UINT8})


def param_from_wire(value: float, wire_type: int, ptype: ParamType) -> float:
    """The value a PARAM_SET means: integer wire types are bytewise (whatever our type is,
    so an integer written to a REAL32 parameter arrives as that integer); REAL32 as is (an
    INT32 parameter then takes it if it is integral — ParamTable checks)."""
    if wire_type in _INT_WIRE_TYPES:
        return float(struct.unpack("<i", struct.pack("<f", value))[0])
    return float(value)


# --------------------------------------------------------------------------- vehicle view
class VehicleView(Protocol):
    """What telemetry reads (the daemon implements it over the embedded simulator)."""

    t_us: int
    estimate: StateEstimate | None
    target: FlatReference | None  # the controller's current reference
    sensor_status: SensorStatus | None
    commander: Commander
    home: GeoPoint
    on_ground: bool
    tracking_error_m: float
    controller: str | None  # the controller flying now (None: rotors idle)
    load: float  # fraction of wall time the simulation loop is busy (SYS_STATUS.load)


def _ms(t_us: int) -> int:
    return (t_us // 1000) & 0xFFFFFFFF


def _i16(v: float) -> int:
    return max(-32768, min(32767, int(round(v))))


def heartbeat(cmdr: Commander) -> Packed:
    base = M.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    if cmdr.armed:
        base |= M.MAV_MODE_FLAG_SAFETY_ARMED
    base |= M.MAV_MODE_FLAG_STABILIZE_ENABLED
    if cmdr.mode in (Mode.MISSION, Mode.TAKEOFF, Mode.LAND, Mode.RTL, Mode.HOLD):
        base |= M.MAV_MODE_FLAG_AUTO_ENABLED | M.MAV_MODE_FLAG_GUIDED_ENABLED
    elif cmdr.mode is Mode.OFFBOARD:
        base |= M.MAV_MODE_FLAG_GUIDED_ENABLED
    status = M.MAV_STATE_ACTIVE if cmdr.armed else M.MAV_STATE_STANDBY
    return packed(M.MAVLINK_MSG_ID_HEARTBEAT, (
        M.MAV_TYPE_QUADROTOR, M.MAV_AUTOPILOT_PX4, base, px4_custom_mode(cmdr.mode), status, 3
    ))


_SENSOR_BITS = {
    SensorId.IMU: M.MAV_SYS_STATUS_SENSOR_3D_GYRO | M.MAV_SYS_STATUS_SENSOR_3D_ACCEL,
    SensorId.MAG: M.MAV_SYS_STATUS_SENSOR_3D_MAG,
    SensorId.BARO: M.MAV_SYS_STATUS_SENSOR_ABSOLUTE_PRESSURE,
    SensorId.POSITION: M.MAV_SYS_STATUS_SENSOR_GPS,
}
_CONTROL_BITS = (
    M.MAV_SYS_STATUS_SENSOR_ANGULAR_RATE_CONTROL | M.MAV_SYS_STATUS_SENSOR_ATTITUDE_STABILIZATION
    | M.MAV_SYS_STATUS_SENSOR_YAW_POSITION | M.MAV_SYS_STATUS_SENSOR_Z_ALTITUDE_CONTROL
    | M.MAV_SYS_STATUS_SENSOR_XY_POSITION_CONTROL | M.MAV_SYS_STATUS_SENSOR_MOTOR_OUTPUTS
    | M.MAV_SYS_STATUS_AHRS | M.MAV_SYS_STATUS_SENSOR_BATTERY
)


def sys_status(v: VehicleView, drop_rate: float) -> Packed:
    present = _CONTROL_BITS | M.MAV_SYS_STATUS_PREARM_CHECK
    health = _CONTROL_BITS
    st = v.sensor_status
    if st is not None:
        for sensor, bits in _SENSOR_BITS.items():
            if sensor in st.present:
                present |= bits
                if sensor in st.healthy:
                    health |= bits
    est = v.estimate
    if est is not None and not est.attitude_valid:
        health &= ~M.MAV_SYS_STATUS_AHRS
    cmdr = v.commander
    if cmdr.armed or cmdr.prearm_reason() is None:
        health |= M.MAV_SYS_STATUS_PREARM_CHECK
    bat = cmdr.battery
    return packed(M.MAVLINK_MSG_ID_SYS_STATUS, (
        present, present, health, max(0, min(1000, int(v.load * 1000))),
        int(bat.voltage_v * 1000), int(bat.current_a * 100), round(bat.soc * 100),
        min(10000, int(drop_rate * 10000)), 0,
        # errors_count1: the paced loop's deadline misses since boot; errors_count2: its
        # largest lateness in ms over the last second; errors_count3: the loop thread's CPU ms
        # on its costliest chunk of the last second (all autopilot-specific fields)
        min(65535, int(getattr(v, "deadline_misses", 0))), min(65535, int(getattr(v, "recent_lateness_ms", 0.0))),
        min(65535, int(getattr(v, "recent_chunk_cpu_ms", 0.0))), 0,
    ))


def attitude(t_us: int, est: StateEstimate) -> Packed:
    r, p, y = quat_to_euler(est.q_ned_frd)
    w = est.rate_frd_rad_s
    return packed(M.MAVLINK_MSG_ID_ATTITUDE, (_ms(t_us), r, p, y, w[0], w[1], w[2]))


def attitude_quaternion(t_us: int, est: StateEstimate) -> Packed:
    q = est.q_ned_frd
    w = est.rate_frd_rad_s
    return packed(M.MAVLINK_MSG_ID_ATTITUDE_QUATERNION, (_ms(t_us), q[0], q[1], q[2], q[3], w[0], w[1], w[2], [1.0, 0.0, 0.0, 0.0]))


def local_position_ned(t_us: int, est: StateEstimate) -> Packed:
    p, u = est.pos_ned_m, est.vel_ned_m_s
    return packed(M.MAVLINK_MSG_ID_LOCAL_POSITION_NED, (_ms(t_us), p[0], p[1], p[2], u[0], u[1], u[2]))


def global_position_int(t_us: int, est: StateEstimate, home: GeoPoint) -> Packed:
    lat, lon, alt = geodetic_from_ned(est.pos_ned_m, home)
    u = est.vel_ned_m_s
    hdg = int(round(math.degrees(est.yaw_rad) % 360.0 * 100)) % 36000
    return packed(M.MAVLINK_MSG_ID_GLOBAL_POSITION_INT, (
        _ms(t_us), int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1000)),
        int(round(-est.pos_ned_m[2] * 1000)), _i16(u[0] * 100), _i16(u[1] * 100), _i16(u[2] * 100), hdg,
    ))


def gps_raw_int(t_us: int, est: StateEstimate, home: GeoPoint, healthy: bool) -> Packed:
    lat, lon, alt = geodetic_from_ned(est.pos_meas_ned_m, home)
    u = est.vel_ned_m_s
    speed = math.hypot(u[0], u[1])
    cog = int(round(math.degrees(math.atan2(u[1], u[0])) % 360.0 * 100)) % 36000 if speed > 0.2 else 65535
    fix = M.GPS_FIX_TYPE_3D_FIX if healthy else M.GPS_FIX_TYPE_NO_FIX
    return packed(M.MAVLINK_MSG_ID_GPS_RAW_INT, (
        t_us, fix, int(round(lat * 1e7)), int(round(lon * 1e7)), int(round(alt * 1000)),
        80, 120, int(speed * 100), cog, 12 if healthy else 0,
        int(round(alt * 1000)), 500, 800, 200, 0, 0,
    ))


def extended_sys_state(cmdr: Commander) -> Packed:
    return packed(M.MAVLINK_MSG_ID_EXTENDED_SYS_STATE, (M.MAV_VTOL_STATE_UNDEFINED, int(cmdr.landed_state)))


def home_position(t_us: int, home: GeoPoint) -> M.MAVLink_message:
    return M.MAVLink_home_position_message(
        int(round(home.lat_deg * 1e7)), int(round(home.lon_deg * 1e7)), int(round(home.alt_amsl_m * 1000)),
        0.0, 0.0, 0.0, [1.0, 0.0, 0.0, 0.0], 0.0, 0.0, 0.0, t_us,
    )


def battery_status(cmdr: Commander) -> Packed:
    bat = cmdr.battery
    cell_mv = int(bat.voltage_v / bat.n_cells * 1000)
    cells = [cell_mv if i < bat.n_cells else 65535 for i in range(10)]
    return packed(M.MAVLINK_MSG_ID_BATTERY_STATUS, (
        0, M.MAV_BATTERY_FUNCTION_ALL, M.MAV_BATTERY_TYPE_LIPO, 32767, cells,
        int(bat.current_a * 100), int(bat.consumed_mah), -1, round(bat.soc * 100), 0,
        M.MAV_BATTERY_CHARGE_STATE_OK, [0, 0, 0, 0], 0, 0,
    ))


def mission_current(cmdr: Commander) -> Packed:
    return packed(M.MAVLINK_MSG_ID_MISSION_CURRENT, (
        cmdr.mission_seq, len(cmdr.mission), int(cmdr.mission_state), 1 if cmdr.mode is Mode.MISSION else 0
    ))


def position_target_local_ned(t_us: int, ref: FlatReference) -> Packed:
    p, u, a = ref.pos_ned_m, ref.vel_ned_m_s, ref.acc_ned_m_s2
    return packed(M.MAVLINK_MSG_ID_POSITION_TARGET_LOCAL_NED, (
        _ms(t_us), M.MAV_FRAME_LOCAL_NED, 0, p[0], p[1], p[2], u[0], u[1], u[2], a[0], a[1], a[2],
        ref.yaw_rad, ref.yaw_rate_rad_s,
    ))


CAPABILITIES = (
    M.MAV_PROTOCOL_CAPABILITY_MISSION_FLOAT | M.MAV_PROTOCOL_CAPABILITY_PARAM_FLOAT
    | M.MAV_PROTOCOL_CAPABILITY_MISSION_INT | M.MAV_PROTOCOL_CAPABILITY_COMMAND_INT
    | M.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE
    | M.MAV_PROTOCOL_CAPABILITY_SET_POSITION_TARGET_LOCAL_NED | M.MAV_PROTOCOL_CAPABILITY_MAVLINK2
)
FLIGHT_SW_VERSION = (1 << 24) | (15 << 16) | (0 << 8) | 255  # PX4 1.15.0 release (semver encoding)


def autopilot_version(system_id: int) -> M.MAVLink_message:
    return M.MAVLink_autopilot_version_message(
        CAPABILITIES, FLIGHT_SW_VERSION, 0, 0, 0, [0] * 8, [0] * 8, [0] * 8, 0, 0,
        0x5153_0000 + system_id, [0] * 18,
    )


STATUSTEXT_MAX = 200  # characters of one event's text (4 STATUSTEXT chunks)


_ASCII = str.maketrans({"°": " deg", "²": "^2", "κ": "k", "→": "->", "≤": "<=", "≥": ">=", "×": "x",
                        "−": "-", "—": "-", "µ": "u", "±": "+/-", "≈": "~"})  # the vehicle's own texts


def printable(raw: str | bytes, limit: int) -> str:
    """Text made safe for a log, a STATUSTEXT or a recording: printable ASCII only (the few
    symbols the vehicle's own messages use spelled out, anything else, escape sequences
    included, shown as ``\\xNN``), at most ``limit`` characters."""
    if isinstance(raw, str):
        raw = raw.translate(_ASCII).encode("utf-8", "replace")
    out = "".join(chr(b) if 32 <= b < 127 else f"\\x{b:02x}" for b in raw[:limit])
    return out if len(out) <= limit else out[: limit - 3] + "..."


def statustext(severity: int, text: str, chunk_id: int) -> list[M.MAVLink_message]:
    """STATUSTEXT, split in 50-byte chunks (id/chunk_seq) when longer."""
    data = text.encode("utf-8", "replace")
    if len(data) <= 50:
        return [M.MAVLink_statustext_message(severity, data, 0, 0)]
    chunks = [data[i : i + 50] for i in range(0, len(data), 50)]
    return [M.MAVLink_statustext_message(severity, c, chunk_id & 0xFFFF, i) for i, c in enumerate(chunks)]


def named_value_float(t_us: int, name: str, value: float) -> Packed:
    return packed(M.MAVLINK_MSG_ID_NAMED_VALUE_FLOAT, (_ms(t_us), name.encode()[:10], value))


def named_value_int(t_us: int, name: str, value: int) -> Packed:
    return packed(M.MAVLINK_MSG_ID_NAMED_VALUE_INT, (_ms(t_us), name.encode()[:10], value))


def sim_state(pos_ned_m, vel_ned_m_s, q_ned_frd, home: GeoPoint) -> Packed:
    """SIM_STATE (as ArduPilot's SITL sends it): the simulator's true pose, for test and
    analysis peers only. Plain tuples in: the link never sees the simulator's types."""
    lat, lon, alt = geodetic_from_ned(pos_ned_m, home)
    roll, pitch, yaw = quat_to_euler(q_ned_frd)
    w, x, y, z = q_ned_frd
    return packed(M.MAVLINK_MSG_ID_SIM_STATE, (
        w, x, y, z, roll, pitch, yaw, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, lat, lon, alt, 0.0, 0.0,
        vel_ned_m_s[0], vel_ned_m_s[1], vel_ned_m_s[2], int(round(lat * 1e7)), int(round(lon * 1e7)),
    ))


# --------------------------------------------------------------------------- inbound
def ned_from_global_int(lat_e7: int, lon_e7: int, alt_m: float, frame: int, home: GeoPoint) -> tuple[float, float, float]:
    """A COMMAND_INT/DO_REPOSITION position → NED about home (relative-alt frames handled)."""
    rel = frame in (M.MAV_FRAME_GLOBAL_RELATIVE_ALT, M.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT)
    alt_amsl = alt_m + home.alt_amsl_m if rel else alt_m
    return ned_from_geodetic(lat_e7 * 1e-7, lon_e7 * 1e-7, alt_amsl, home)


_IGNORE_POS = 0b000000111
_IGNORE_VEL = 0b000111000
_IGNORE_ACC = 0b111000000
_FORCE = 0b1000000000
_IGNORE_YAW = 0b10000000000
_IGNORE_YAW_RATE = 0b100000000000


def offboard_target(msg: M.MAVLink_message) -> OffboardTarget | None:
    """SET_POSITION_TARGET_LOCAL_NED → OffboardTarget (LOCAL_NED frame only; None otherwise)."""
    if msg.coordinate_frame != M.MAV_FRAME_LOCAL_NED:
        return None
    m = msg.type_mask

    def vec(ignore: int, a: float, b: float, c: float):
        if m & ignore == ignore:
            return None
        v = (float(a), float(b), float(c))
        return v if all(math.isfinite(x) for x in v) else None

    yaw = None if m & _IGNORE_YAW or not math.isfinite(msg.yaw) else float(msg.yaw)
    yaw_rate = None if m & _IGNORE_YAW_RATE or not math.isfinite(msg.yaw_rate) else float(msg.yaw_rate)
    return OffboardTarget(
        pos_ned_m=vec(_IGNORE_POS, msg.x, msg.y, msg.z),
        vel_ned_m_s=vec(_IGNORE_VEL, msg.vx, msg.vy, msg.vz),
        acc_ned_m_s2=None if m & _FORCE else vec(_IGNORE_ACC, msg.afx, msg.afy, msg.afz),
        yaw_rad=yaw,
        yaw_rate_rad_s=yaw_rate,
    )
