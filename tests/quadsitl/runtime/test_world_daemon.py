"""The daemon's simulated world, steered as a ground station does: SIM_* parameters and
MAV_CMD_INJECT_FAILURE through the real LinkCore (bytes in, bytes out), the vehicle flown in
lockstep simulated time by the daemon's own wiring (``Daemon`` built, never started: no sockets).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
from pymavlink.dialects.v20 import common as M

from firmware_sim.bus import GroundEventKind, SensorId
from quadsitl.commander.state import Mode
from quadsitl.link import convert
from quadsitl.params import ParamType
from quadsitl.runtime.daemon import Daemon, DaemonConfig


class Gcs:
    """A pymavlink client wired in memory to a daemon's link; the daemon flown in lockstep."""

    def __init__(self, world: Path | None = None) -> None:
        self.d = Daemon(DaemonConfig(speed=None, instance=90, boot_targets=((), ()), world=world))
        self.es = self.d.es
        self.client = M.MAVLink(None, srcSystem=255, srcComponent=190)
        self.inbox: list = []
        self.texts: list[str] = []
        self.events: list = []
        self.max_tilt_deg = 0.0

    def _take(self, datagrams) -> list:
        out = []
        for data in datagrams:
            out += [m for m in (self.client.parse_buffer(data) or []) if not isinstance(m, M.MAVLink_bad_data)]
        self.inbox += out
        self.texts += [m.text for m in out if m.get_type() == "STATUSTEXT"]
        return out

    def send(self, msg) -> list:
        data = msg.pack(self.client)
        self.client.seq = (self.client.seq + 1) % 256
        return self._take(self.d.link.receive(bytes(data), self.es.t_us))

    def param_set(self, name: str, value: float) -> float:
        ptype = self.d.params.spec(name).type
        wire = convert.param_to_wire(value, ptype)
        mtype = M.MAV_PARAM_TYPE_INT32 if ptype is ParamType.INT32 else M.MAV_PARAM_TYPE_REAL32
        out = self.send(M.MAVLink_param_set_message(self.d.system_id, 1, name.encode(), wire, mtype))
        (pv,) = [m for m in out if m.get_type() == "PARAM_VALUE"]
        return convert.param_from_wire(pv.param_value, pv.param_type, ptype)

    def inject(self, unit: int, ftype: int, instance: float = 0.0) -> int:
        out = self.send(M.MAVLink_command_long_message(self.d.system_id, 1, M.MAV_CMD_INJECT_FAILURE, 0,
                                                       unit, ftype, instance, 0, 0, 0, 0))
        (ack,) = [m for m in out if m.get_type() == "COMMAND_ACK"]
        return ack.result

    def run(self, seconds: float) -> None:
        """Fly ``seconds`` in 20 ms chunks as the daemon does, serving the link's ticks."""
        end = self.es.t_us + round(seconds * 1e6)
        while self.es.t_us < end:
            self.es.run_until(self.es.t_us + 20_000)
            self._take(self.d.link.tick(self.es.t_us))
            if self.d.observer.announce:
                names, self.d.observer.announce = self.d.observer.announce, []
                self._take(self.d.link.encode([self.d.link.params.value_msg(self.d.params.index_of(n)) for n in names]))
            _, x, y, _ = self.es.truth.q_ned_frd
            self.max_tilt_deg = max(self.max_tilt_deg, math.degrees(math.acos(min(1.0, 1.0 - 2.0 * (x * x + y * y)))))
            self.events += self.d.es.sim.drain_events()

    def take_off(self, alt_m: float) -> None:
        self.run(3.0)
        cmdr = self.d.commander
        assert cmdr.arm(self.es.t_us).ok and cmdr.takeoff(self.es.t_us, alt_m).ok
        self.run(12.0)
        assert -self.es.truth.pos_ned_m[2] == pytest.approx(alt_m, abs=0.5)

    def latest(self, kind: str):
        return [m for m in self.inbox if m.get_type() == kind][-1]


# --------------------------------------------------------------------------- SIM_* parameters
def test_sim_wind_parameters_set_the_simulated_wind_from_now_on() -> None:
    g = Gcs()
    g.run(1.0)
    assert g.param_set("SIM_WIND_DIR", 90.0) == 90.0  # from the east ...
    assert g.param_set("SIM_WIND_SPD", 4.0) == 4.0
    g.run(0.1)
    assert g.es.truth.wind_ned_m_s == pytest.approx((0.0, -4.0, 0.0), abs=1e-9)  # ... blowing west
    g.param_set("SIM_WIND_DIR_Z", 30.0)  # rising air: NED z negative
    g.run(0.1)
    assert g.es.truth.wind_ned_m_s == pytest.approx((0.0, -4.0 * math.cos(math.radians(30)), -2.0), abs=1e-9)
    g.param_set("SIM_WIND_TURB", 1.2)
    assert g.es.sim.wind_config.dryden.intensity_m_s == pytest.approx(1.2)  # float32 on the wire
    # a value out of range is refused and changes nothing
    assert g.param_set("SIM_WIND_SPD", 80.0) == 4.0
    assert any("SIM_WIND_SPD" in t for t in g.texts)


def test_gust_trigger_fires_one_gust_and_reads_zero_after_it() -> None:
    g = Gcs()
    g.run(1.0)
    g.param_set("SIM_GUST_SPD", 6.0)
    g.param_set("SIM_GUST_DUR", 2.0)
    assert g.param_set("SIM_GUST_TRIG", 1) == 1  # from the north (SIM_WIND_DIR 0): blows south
    g.run(1.0)
    assert g.es.truth.wind_ned_m_s == pytest.approx((-6.0, 0.0, 0.0), abs=0.05)  # mid-gust: its peak
    g.run(1.2)
    assert g.es.truth.wind_ned_m_s == pytest.approx((0.0, 0.0, 0.0), abs=1e-9)
    assert g.d.params.get_int("SIM_GUST_TRIG") == 0
    pv = [m for m in g.inbox if m.get_type() == "PARAM_VALUE" and m.param_id == "SIM_GUST_TRIG"]
    assert convert.param_from_wire(pv[-1].param_value, pv[-1].param_type, ParamType.INT32) == 0


def test_noise_scale_multiplies_the_world_files(tmp_path) -> None:
    world = tmp_path / "w.yaml"
    world.write_text("sensor_noise_scale: 0.5\nwind: {steady_ned_m_s: [1, 0, 0]}\n")
    g = Gcs(world)
    assert g.es.sim.sensors.noise_scale == 0.5
    g.param_set("SIM_NOISE_SCL", 3.0)
    assert g.es.sim.sensors.noise_scale == 1.5
    g.param_set("SIM_WIND_SPD", 2.0)  # added to the file's steady wind (SIM_WIND_DIR 0: south)
    g.run(0.1)
    assert g.es.truth.wind_ned_m_s == pytest.approx((-1.0, 0.0, 0.0), abs=1e-9)


# --------------------------------------------------------------------------- failure injection
def test_injection_refused_unless_sys_failure_en() -> None:
    g = Gcs()
    g.run(1.0)
    assert g.inject(M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF) == M.MAV_RESULT_DENIED
    assert SensorId.POSITION in g.es.sensor_status.healthy
    assert any("SYS_FAILURE_EN" in t for t in g.texts)


@pytest.mark.parametrize("unit, ftype, sensor, healthy", [
    (M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF, SensorId.POSITION, False),
    (M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_STUCK, SensorId.POSITION, False),
    (M.FAILURE_UNIT_SENSOR_BARO, M.FAILURE_TYPE_GARBAGE, SensorId.BARO, False),
    (M.FAILURE_UNIT_SENSOR_MAG, M.FAILURE_TYPE_INTERMITTENT, SensorId.MAG, False),
    (M.FAILURE_UNIT_SENSOR_GYRO, M.FAILURE_TYPE_STUCK, SensorId.IMU, False),
    (M.FAILURE_UNIT_SENSOR_ACCEL, M.FAILURE_TYPE_OFF, SensorId.IMU, False),
    (M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_WRONG, SensorId.POSITION, True),
    (M.FAILURE_UNIT_SENSOR_BARO, M.FAILURE_TYPE_SLOW, SensorId.BARO, True),
    (M.FAILURE_UNIT_SENSOR_MAG, M.FAILURE_TYPE_DELAYED, SensorId.MAG, True),
])
def test_sensor_failures_map_onto_the_bus_and_ok_restores(unit, ftype, sensor, healthy) -> None:
    g = Gcs()
    g.param_set("SYS_FAILURE_EN", 1)
    g.run(0.5)
    assert g.inject(unit, ftype, 0) == M.MAV_RESULT_ACCEPTED
    g.run(0.5)
    assert (sensor in g.es.sensor_status.healthy) is healthy
    sys_status = g.latest("SYS_STATUS")
    bits = convert._SENSOR_BITS[sensor]
    assert bool(sys_status.onboard_control_sensors_health & bits) is healthy
    if not healthy:
        assert g.d.commander.arm(g.es.t_us).result.value == "denied"  # the arming check refuses
    assert g.inject(unit, M.FAILURE_TYPE_OK, 0) == M.MAV_RESULT_ACCEPTED
    g.run(1.5)
    assert sensor in g.es.sensor_status.healthy
    assert g.latest("SYS_STATUS").onboard_control_sensors_health & bits == bits


@pytest.mark.parametrize("unit, ftype, instance, result", [
    (M.FAILURE_UNIT_SENSOR_ACCEL, M.FAILURE_TYPE_WRONG, 0, M.MAV_RESULT_UNSUPPORTED),
    (M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_STUCK, 1, M.MAV_RESULT_UNSUPPORTED),
    (M.FAILURE_UNIT_SYSTEM_BATTERY, M.FAILURE_TYPE_OFF, 0, M.MAV_RESULT_UNSUPPORTED),
    (M.FAILURE_UNIT_SENSOR_OPTICAL_FLOW, M.FAILURE_TYPE_OFF, 0, M.MAV_RESULT_UNSUPPORTED),
    (M.FAILURE_UNIT_SENSOR_GPS, 99, 0, M.MAV_RESULT_UNSUPPORTED),
    (M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, 5, M.MAV_RESULT_DENIED),
    (M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OFF, 2, M.MAV_RESULT_DENIED),
    (math.nan, M.FAILURE_TYPE_OFF, 0, M.MAV_RESULT_UNSUPPORTED),
])
def test_combinations_the_hardware_cannot_express(unit, ftype, instance, result) -> None:
    g = Gcs()
    g.param_set("SYS_FAILURE_EN", 1)
    assert g.inject(unit, ftype, instance) == result
    assert g.es.sensor_status.healthy == g.es.sensor_status.present


def test_motor_off_and_ok_on_the_rotors() -> None:
    g = Gcs()
    g.param_set("SYS_FAILURE_EN", 1)
    g.take_off(5.0)
    assert g.inject(M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OFF, 3) == M.MAV_RESULT_ACCEPTED
    g.run(0.2)
    assert g.es.truth.rotor_thrust_n[2] == 0.0  # instance 3 is the profile's third rotor
    assert g.inject(M.FAILURE_UNIT_SYSTEM_MOTOR, M.FAILURE_TYPE_OK, 3) == M.MAV_RESULT_ACCEPTED
    g.run(0.2)
    assert g.es.truth.rotor_thrust_n[2] > 1.0


@pytest.mark.parametrize("ftype", [M.FAILURE_TYPE_OFF, M.FAILURE_TYPE_STUCK, M.FAILURE_TYPE_GARBAGE])
def test_gps_failure_in_flight_descends_lands_and_ok_restores(ftype) -> None:
    """PX4's position-loss failsafe: a descent the GCS sees as Land, then no arming until the
    fix is back. A stuck or garbage GPS is unhealthy, so its fixes never reach the estimator:
    the same position loss as a GPS that is off."""
    g = Gcs()
    g.param_set("SYS_FAILURE_EN", 1)
    g.take_off(8.0)
    assert g.inject(M.FAILURE_UNIT_SENSOR_GPS, ftype) == M.MAV_RESULT_ACCEPTED
    g.run(1.0)
    assert g.latest("GPS_RAW_INT").fix_type == M.GPS_FIX_TYPE_NO_FIX
    g.run(1.0)
    assert g.d.commander.mode is Mode.LAND
    assert g.latest("HEARTBEAT").custom_mode == convert.px4_custom_mode(Mode.LAND)
    assert any("Position estimate lost" in t for t in g.texts)
    # the descent without a fix is the PID's whatever QS_CTRL says (its horizontal loops hold
    # level on the attitude; GPI closes its loop on position), and the vehicle says so
    assert g.d.params.controller_choice() == "paper" and g.es.stack.active == "pid"
    ctrl = [m.value for m in g.inbox if m.get_type() == "NAMED_VALUE_INT" and m.name.rstrip("\x00") == "CTRL"]
    assert 1 in ctrl and ctrl[-1] == 0  # GPI took off; the PID descends
    assert "Controller pid: cascaded PID baseline" in g.texts
    for mode in (Mode.HOLD, Mode.POSITION, Mode.RTL, Mode.MISSION):  # all need a position
        assert not g.d.commander.set_mode(mode, g.es.t_us).ok
    assert not g.d.commander.reposition(g.es.t_us, (5.0, 0.0, -8.0), None, None).ok
    g.d.commander._failsafe(2, g.es.t_us, "test: a return")  # e.g. link loss: no position to return with
    assert g.d.commander.mode is Mode.LAND
    g.run(20.0)
    assert g.es.truth.on_ground and not g.d.commander.armed
    assert not [e for e in g.events if e.kind is GroundEventKind.HARD_IMPACT]
    assert math.hypot(*g.es.truth.pos_ned_m[:2]) < 3.0  # level descent, no fix: it drifts a little
    assert not g.d.commander.arm(g.es.t_us).ok
    assert g.inject(M.FAILURE_UNIT_SENSOR_GPS, M.FAILURE_TYPE_OK) == M.MAV_RESULT_ACCEPTED
    g.run(2.0)
    assert g.latest("GPS_RAW_INT").fix_type == M.GPS_FIX_TYPE_3D_FIX
    assert g.d.commander.arm(g.es.t_us).ok


# --------------------------------------------------------------------------- a weak motor
def test_motor_at_80_percent_is_flown_by_the_default_controller(tmp_path) -> None:
    """A world file weakens rotor 1 to 80 % thrust from boot; the daemon's default controller
    (whatever QS_CTRL's default selects) takes off, holds, moves and lands without a crash."""
    world = tmp_path / "weak.yaml"
    world.write_text("faults: [{kind: rotor_thrust_loss, rotor_index: 0, fraction: 0.2, start_s: 0}]\n")
    g = Gcs(world)
    assert g.d.params.get("QS_CTRL") == g.d.params.spec("QS_CTRL").default
    g.take_off(5.0)
    g.run(5.0)
    p = g.es.truth.pos_ned_m
    assert math.dist(p, (0.0, 0.0, -5.0)) < 1.0
    assert g.d.commander.reposition(g.es.t_us, (8.0, 0.0, -5.0), None, None).ok
    g.run(12.0)
    assert math.dist(g.es.truth.pos_ned_m, (8.0, 0.0, -5.0)) < 1.0
    assert g.d.commander.land(g.es.t_us).ok
    g.run(15.0)
    assert g.es.truth.on_ground and not g.d.commander.armed
    assert not [e for e in g.events if e.kind is GroundEventKind.HARD_IMPACT]
    assert g.max_tilt_deg < math.degrees(g.es.sim.profile.max_tilt_rad)  # never beyond its limit
    assert max(g.es.truth.rotor_thrust_n) < 1e-6  # disarmed: the rotors have spun down


def test_an_injection_is_said_on_statustext() -> None:
    g = Gcs()
    g.param_set("SYS_FAILURE_EN", 1)
    g.inject(M.FAILURE_UNIT_SENSOR_BARO, M.FAILURE_TYPE_OFF)
    g.run(0.1)
    assert "Failure injected: baro off" in g.texts


def test_a_parameter_change_is_a_rerun_text_entry() -> None:
    """The daemon's recording hook (the tlog holds the PARAM_SET itself)."""

    class Texts:  # the one RerunLogger method the hook calls
        def __init__(self) -> None:
            self.lines: list[str] = []

        def text(self, t_us: int, text: str, level: str = "INFO") -> None:
            self.lines.append(text)

    g = Gcs()
    g.d.rerun = Texts()
    g.param_set("SIM_WIND_SPD", 2.5)
    g.param_set("SIM_WIND_SPD", 99.0)  # refused: recorded as the refusal, not as a change
    assert [t for t in g.d.rerun.lines if t.startswith("param ")] == ["param SIM_WIND_SPD = 2.5"]
    assert any(t.startswith("Param refused: SIM_WIND_SPD") for t in g.d.rerun.lines)
