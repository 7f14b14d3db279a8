"""pymavlink (mavutil) as a plain client of ``quadsitl up`` over loopback UDP.

Instances 10..13 (ports 18580.., 14590..), no boot-time send targets, ``--speed 5``.
"""

from __future__ import annotations

import math
import os
import random
import select
import socket
import threading
import time
from contextlib import nullcontext

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

from .daemon_proc import DaemonProcess

pytestmark = pytest.mark.peer
ML = mavutil.mavlink
SPEED = 5.0
HOME = (47.397742, 8.545594, 488.0)


@pytest.fixture(scope="module")
def module_tlog(tmp_path_factory):
    return tmp_path_factory.mktemp("tlog") / "flight.tlog"


@pytest.fixture(scope="module")
def daemon(module_tlog):
    # with --tlog: the module's last test reads it, and stops this vehicle with SIGINT
    d = DaemonProcess(10, str(SPEED), extra=["--tlog", str(module_tlog)]).start()
    yield d
    assert d.stop() == 0, "".join(d.output)


def connect(port: int, sysid_expected: int | None = None, timeout_s: float = 10.0):
    m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=255, source_component=190,
                                   dialect="common")
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if hb is not None and hb.get_srcComponent() == 1:
            if sysid_expected is not None:
                assert hb.get_srcSystem() == sysid_expected
            m.target_system, m.target_component = hb.get_srcSystem(), 1
            return m
    raise AssertionError("no heartbeat from the vehicle")


def wait(m, kind, timeout_s=5.0, cond=lambda msg: True):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = m.recv_match(type=kind, blocking=True, timeout=0.2)
        if msg is not None and cond(msg):
            return msg
    return None


def drain(m) -> None:
    """Read what queued up while the test was busy elsewhere: a client socket holds only a
    few hundred datagrams, and a reply arriving at a full buffer is lost (by the kernel)."""
    while m.recv_match(blocking=False) is not None:
        pass


def latest(m, kind, cond=lambda msg: True):
    """The newest message of ``kind`` (drains what queued up while the test was not reading)."""
    last = None
    while True:
        msg = m.recv_match(blocking=False)
        if msg is None:
            break
        if msg.get_type() == kind and cond(msg):
            last = msg
    return last or wait(m, kind, cond=cond)


def test_heartbeat_rate_in_simulated_time(daemon):
    m = connect(daemon.gcs_port, daemon.sysid)
    hb, t_first, t_last = 0, None, None
    deadline = time.monotonic() + 20.0 / SPEED * 1.5
    while time.monotonic() < deadline:
        msg = m.recv_match(type=["HEARTBEAT", "ATTITUDE"], blocking=True, timeout=0.5)
        if msg is None:
            continue
        if msg.get_type() == "ATTITUDE":
            if t_first is None:
                t_first = msg.time_boot_ms
            t_last = msg.time_boot_ms
            if t_last - t_first >= 20_000:
                break
        elif t_first is not None:
            hb += 1
            assert (msg.type, msg.autopilot) == (ML.MAV_TYPE_QUADROTOR, ML.MAV_AUTOPILOT_PX4)
            assert msg.base_mode & ML.MAV_MODE_FLAG_CUSTOM_MODE_ENABLED
    sim_s = (t_last - t_first) / 1000.0
    assert sim_s >= 19.0
    assert abs(hb / sim_s - 1.0) < 0.15, (hb, sim_s)


def test_autopilot_version_on_request(daemon):
    m = connect(daemon.gcs_port)
    m.mav.command_long_send(m.target_system, 1, ML.MAV_CMD_REQUEST_MESSAGE, 0, ML.MAVLINK_MSG_ID_AUTOPILOT_VERSION, 0, 0, 0, 0, 0, 0)
    ack = wait(m, "COMMAND_ACK", cond=lambda a: a.command == ML.MAV_CMD_REQUEST_MESSAGE)
    assert ack is not None and ack.result == ML.MAV_RESULT_ACCEPTED
    av = wait(m, "AUTOPILOT_VERSION")
    assert av is not None
    for bit in (ML.MAV_PROTOCOL_CAPABILITY_MISSION_INT, ML.MAV_PROTOCOL_CAPABILITY_COMMAND_INT,
                ML.MAV_PROTOCOL_CAPABILITY_MAVLINK2, ML.MAV_PROTOCOL_CAPABILITY_PARAM_ENCODE_BYTEWISE):
        assert av.capabilities & bit


def test_unknown_command_is_unsupported(daemon):
    m = connect(daemon.gcs_port)
    m.mav.command_long_send(m.target_system, 1, 31999, 0, *([math.nan] * 7))
    ack = wait(m, "COMMAND_ACK", cond=lambda a: a.command == 31999)
    assert ack is not None and ack.result == ML.MAV_RESULT_UNSUPPORTED
    assert (ack.target_system, ack.target_component) == (255, 190)


def test_complete_parameter_list(daemon):
    m = connect(daemon.gcs_port)
    m.mav.param_request_list_send(m.target_system, 1)
    got: dict[int, str] = {}
    count = None
    deadline = time.monotonic() + 10.0
    while time.monotonic() < deadline and (count is None or len(got) < count):
        p = m.recv_match(type="PARAM_VALUE", blocking=True, timeout=0.5)
        if p is None:
            continue
        count = p.param_count
        got[p.param_index] = p.param_id
    assert count is not None and sorted(got) == list(range(count))
    assert {"MIS_TAKEOFF_ALT", "MPC_XY_CRUISE", "RTL_RETURN_ALT", "QS_CTRL"} <= set(got.values())


# --------------------------------------------------------------------------- missions
def waypoints(n: int, alt: float = 10.0, spacing_m: float = 5.0):
    lat0, lon0, _ = HOME
    out = []
    for i in range(n):
        lat = lat0 + (spacing_m * (i + 1)) / 111_111.0
        lon = lon0 + (spacing_m * (i % 2)) / (111_111.0 * math.cos(math.radians(lat0)))
        out.append(dict(seq=i, frame=ML.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, command=ML.MAV_CMD_NAV_WAYPOINT,
                        current=1 if i == 0 else 0, autocontinue=1, param1=0.0, param2=1.0, param3=0.0,
                        param4=math.nan, x=int(lat * 1e7), y=int(lon * 1e7), z=alt + i, mission_type=0))
    return out


def upload(m, items, timeout_s: float = 60.0):
    """A client upload loop: COUNT (resent while nothing is requested), items on request."""
    m.mav.mission_count_send(m.target_system, 1, len(items), 0)
    last_sent = None  # seq of the last item sent
    last_io = time.monotonic()
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        msg = m.recv_match(type=["MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"], blocking=True, timeout=0.3)
        if msg is None:
            if time.monotonic() - last_io > 1.0:
                # silence: COUNT again if nothing was requested yet, else the last item again
                # (after the last one, that is how a lost final ACK is recovered)
                if last_sent is None:
                    m.mav.mission_count_send(m.target_system, 1, len(items), 0)
                else:
                    m.mav.mission_item_int_send(m.target_system, 1, **items[last_sent])
                last_io = time.monotonic()
            continue
        if msg.target_system != 255:
            continue
        if msg.get_type() == "MISSION_ACK":
            return msg.type
        last_sent = msg.seq
        last_io = time.monotonic()
        m.mav.mission_item_int_send(m.target_system, 1, **items[msg.seq])
    return None


def download(m, timeout_s: float = 30.0):
    m.mav.mission_request_list_send(m.target_system, 1, 0)
    cnt = wait(m, "MISSION_COUNT", timeout_s=5.0, cond=lambda c: c.target_system == 255)
    assert cnt is not None
    got = {}
    deadline = time.monotonic() + timeout_s
    while len(got) < cnt.count and time.monotonic() < deadline:
        missing = [s for s in range(cnt.count) if s not in got][:5]
        for s in missing:
            m.mav.mission_request_int_send(m.target_system, 1, s, 0)
        t_end = time.monotonic() + 0.5
        while time.monotonic() < t_end:
            it = m.recv_match(type="MISSION_ITEM_INT", blocking=True, timeout=0.1)
            if it is not None and it.target_system == 255:
                got[it.seq] = it
    m.mav.mission_ack_send(m.target_system, 1, 0, 0)
    return [got[i] for i in range(cnt.count)]


def same(items, back) -> bool:
    for a, b in zip(items, back, strict=True):
        for k, v in a.items():
            w = getattr(b, k)
            if isinstance(v, float) and math.isnan(v):
                if not math.isnan(w):
                    return False
            elif (abs(v - w) > 1e-4) if isinstance(v, float) else v != w:
                return False
    return True


class LossyRelay:
    """UDP relay dropping a fraction of the datagrams in each direction (seeded)."""

    def __init__(self, target_port: int, drop: float, seed: int = 7) -> None:
        self.client_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.client_side.bind(("127.0.0.1", 0))
        self.port = self.client_side.getsockname()[1]
        self.vehicle_side = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.vehicle_side.bind(("127.0.0.1", 0))
        self.target = ("127.0.0.1", target_port)
        self.drop = drop
        self.rng = random.Random(seed)
        self.client_addr = None
        self.dropped = self.passed = 0
        self._stop = threading.Event()
        self._thread = threading.Thread(target=self._run, daemon=True)
        self._thread.start()

    def _run(self) -> None:
        socks = [self.client_side, self.vehicle_side]
        while not self._stop.is_set():
            ready, _, _ = select.select(socks, [], [], 0.1)
            for s in ready:
                data, addr = s.recvfrom(65536)
                if self.rng.random() < self.drop:
                    self.dropped += 1
                    continue
                self.passed += 1
                if s is self.client_side:
                    self.client_addr = addr
                    self.vehicle_side.sendto(data, self.target)
                elif self.client_addr is not None:
                    self.client_side.sendto(data, self.client_addr)

    def close(self) -> None:
        self._stop.set()
        self._thread.join(timeout=2)
        self.client_side.close()
        self.vehicle_side.close()


def test_mission_upload_through_20_percent_loss_and_round_trip(daemon):
    relay = LossyRelay(daemon.gcs_port, drop=0.2)
    try:
        m = connect(relay.port)
        items = waypoints(12)
        assert upload(m, items) == ML.MAV_MISSION_ACCEPTED
        assert relay.dropped > 0
    finally:
        relay.close()
    direct = connect(daemon.gcs_port)
    assert same(items, download(direct))


def test_invalid_items_get_precise_errors_and_old_mission_is_kept(daemon):
    m = connect(daemon.gcs_port)
    good = waypoints(3)
    assert upload(m, good) == ML.MAV_MISSION_ACCEPTED
    bad_cmd = waypoints(3)
    bad_cmd[1]["command"] = 31999
    assert upload(m, bad_cmd) == ML.MAV_MISSION_UNSUPPORTED
    bad_alt = waypoints(3)
    bad_alt[2]["z"] = math.nan
    assert upload(m, bad_alt) == ML.MAV_MISSION_INVALID_PARAM7
    bad_lat = waypoints(3)
    bad_lat[0]["x"] = 950_000_000
    assert upload(m, bad_lat) == ML.MAV_MISSION_INVALID_PARAM5_X
    assert same(good, download(m))


def test_garbage_burst_leaves_heartbeats_and_control_loop_running(daemon):
    m = connect(daemon.gcs_port)
    first = latest(m, "ATTITUDE")
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    rng = random.Random(3)
    t0 = time.monotonic()
    for i in range(3000):
        n = rng.randrange(1, 300)
        data = bytes(rng.randrange(256) for _ in range(n))
        if i % 3 == 0:
            data = b"\xfd" + data  # looks like a MAVLink 2 frame start
        s.sendto(data, ("127.0.0.1", daemon.gcs_port))
    s.close()
    burst_s = time.monotonic() - t0
    m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
    hb = wait(m, "HEARTBEAT", timeout_s=5.0)
    assert hb is not None
    time.sleep(1.0)
    drain(m)
    m.mav.param_request_read_send(m.target_system, 1, b"MIS_TAKEOFF_ALT", -1)
    p = wait(m, "PARAM_VALUE", timeout_s=5.0, cond=lambda v: v.param_id == "MIS_TAKEOFF_ALT")
    assert p is not None
    last = latest(m, "ATTITUDE")
    wall = time.monotonic() - t0
    sim = (last.time_boot_ms - first.time_boot_ms) / 1000.0
    # simulated time kept advancing through the burst (loosely: the machine is shared)
    assert sim > 2.0 and sim > 0.2 * SPEED * (wall - burst_s), (sim, wall, burst_s)
    # and the garbage was counted: SYS_STATUS reports the drop rate
    ss = latest(m, "SYS_STATUS")
    assert ss.drop_rate_comm > 0


def test_two_instances_side_by_side(daemon):
    # the module's vehicle is one of the two (one daemon start less); the parameter is set on
    # the new one, so the module's vehicle is left as it was
    with DaemonProcess(13, str(SPEED)) as b:
        a = daemon
        assert a.sysid != b.sysid
        ma = connect(a.gcs_port, a.sysid)
        mb = connect(b.api_port, b.sysid)
        drain(mb)
        mb.mav.param_set_send(b.sysid, 1, b"MPC_XY_CRUISE", 3.0, ML.MAV_PARAM_TYPE_REAL32)
        pb = wait(mb, "PARAM_VALUE", cond=lambda v: v.param_id == "MPC_XY_CRUISE")
        assert pb is not None and pb.param_value == pytest.approx(3.0)
        assert pb.get_srcSystem() == b.sysid
        drain(ma)
        ma.mav.param_request_read_send(a.sysid, 1, b"MPC_XY_CRUISE", -1)
        pa = wait(ma, "PARAM_VALUE", cond=lambda v: v.param_id == "MPC_XY_CRUISE")
        assert pa is not None and pa.param_value == pytest.approx(5.0)  # its own table
        assert pa.get_srcSystem() == a.sysid


def test_params_and_mission_survive_a_restart(tmp_path):
    items = waypoints(4)
    with DaemonProcess(16, str(SPEED), state_dir=tmp_path) as d:
        m = connect(d.gcs_port, d.sysid)
        m.mav.param_set_send(d.sysid, 1, b"RTL_RETURN_ALT", 42.0, ML.MAV_PARAM_TYPE_REAL32)
        assert wait(m, "PARAM_VALUE", cond=lambda v: v.param_id == "RTL_RETURN_ALT" and v.param_value == 42.0)
        assert upload(m, items) == ML.MAV_MISSION_ACCEPTED
    assert d.proc.returncode == 0  # SIGTERM: clean stop, state flushed
    with DaemonProcess(16, str(SPEED), state_dir=tmp_path) as d:
        m = connect(d.gcs_port, d.sysid)
        m.mav.param_request_read_send(d.sysid, 1, b"RTL_RETURN_ALT", -1)
        p = wait(m, "PARAM_VALUE", cond=lambda v: v.param_id == "RTL_RETURN_ALT")
        assert p is not None and p.param_value == pytest.approx(42.0)
        assert same(items, download(m))


def test_offboard_position_stream_then_hold_when_it_stops(daemon):
    # the module's vehicle (one daemon start less); it leaves it flying, so only the tlog test,
    # which stops it, comes after
    with nullcontext(daemon) as d:
        m = connect(d.gcs_port, d.sysid)
        assert wait(m, "SYS_STATUS", cond=lambda s: s.onboard_control_sensors_health & ML.MAV_SYS_STATUS_PREARM_CHECK)
        # the offboard protocol, flown by the default controller (GPI)
        mask = 0b0000_1001_1111_1000  # position + yaw only (velocity, acceleration, yaw rate ignored)
        target = (4.0, -3.0, -5.0)

        def stream(n: int) -> None:
            for _ in range(n):
                m.mav.set_position_target_local_ned_send(0, d.sysid, 1, ML.MAV_FRAME_LOCAL_NED, mask, *target,
                                                         0, 0, 0, 0, 0, 0, 0.5, 0)
                m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                time.sleep(0.05)

        stream(5)
        m.mav.command_long_send(d.sysid, 1, ML.MAV_CMD_COMPONENT_ARM_DISARM, 0, 1, 0, 0, 0, 0, 0, 0)
        assert wait(m, "COMMAND_ACK", cond=lambda a: a.command == ML.MAV_CMD_COMPONENT_ARM_DISARM).result == ML.MAV_RESULT_ACCEPTED
        m.mav.command_long_send(d.sysid, 1, ML.MAV_CMD_DO_SET_MODE, 0, 1, 6, 0, 0, 0, 0, 0)
        assert wait(m, "COMMAND_ACK", cond=lambda a: a.command == ML.MAV_CMD_DO_SET_MODE).result == ML.MAV_RESULT_ACCEPTED
        lp = None
        t_end = time.monotonic() + 30.0  # bounded; normally ~25 s simulated ≈ 5 s wall
        while time.monotonic() < t_end:
            stream(20)  # 20 Hz setpoints (wall clock)
            lp = latest(m, "LOCAL_POSITION_NED")
            if math.dist((lp.x, lp.y, lp.z), target) < 0.5:
                break
        assert math.dist((lp.x, lp.y, lp.z), target) < 0.5
        hb = latest(m, "HEARTBEAT", cond=lambda h: h.get_srcComponent() == 1)
        assert hb.custom_mode == 6 << 16  # OFFBOARD
        # stop streaming: after COM_OF_LOSS_T the vehicle holds (PX4's proof-of-life rule)
        t0 = time.monotonic()
        hold = None
        while time.monotonic() - t0 < 5.0 and hold is None:
            m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
            hold = wait(m, "HEARTBEAT", timeout_s=0.5, cond=lambda h: h.get_srcComponent() == 1 and h.custom_mode == 0x03040000)
        assert hold is not None


def test_tlog_records_both_directions_and_sigint_stops_cleanly(daemon, module_tlog):
    # the module's vehicle, started with --tlog (one daemon start less); the module's last
    # test, as it stops that vehicle
    import signal

    from quadsitl.log.tlog import read_tlog

    tlog = module_tlog
    d = daemon
    try:
        m = connect(d.gcs_port, d.sysid)
        m.mav.param_request_read_send(d.sysid, 1, b"MPC_XY_CRUISE", -1)
        assert wait(m, "PARAM_VALUE", cond=lambda v: v.param_id == "MPC_XY_CRUISE")
    finally:
        rc = d.stop(sig=signal.SIGINT)
    assert rc == 0, "".join(d.output)
    assert any(line.startswith("stopped at") for line in d.output)
    msgs = [m for _, m in read_tlog(tlog)]
    kinds = {(m.get_type(), m.get_srcSystem()) for m in msgs}
    assert ("HEARTBEAT", d.sysid) in kinds and ("PARAM_VALUE", d.sysid) in kinds
    assert ("PARAM_REQUEST_READ", 255) in kinds and ("HEARTBEAT", 255) in kinds
