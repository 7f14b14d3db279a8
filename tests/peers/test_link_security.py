"""``quadsitl up`` attacked and used over loopback UDP (instances 20..24): real pymavlink signing
(``setup_signing``), MAVProxy's ``signing key``, reflection/amplification probes, ``kill -9``
right after each acknowledgement, and the project's mission client through a lossy relay."""

from __future__ import annotations

import asyncio
import math
import os
import random
import signal
import socket
import threading
import time

import pytest

os.environ.setdefault("MAVLINK20", "1")
from pymavlink import mavutil

from mission.mavlink_items import Cmd, Frame, MissionItem
from quadsitl.link.signing import load_key, new_key_file, write_key

from .daemon_proc import DaemonProcess, bytes_back, bytes_back_each
from .test_pymavlink_peer import wait as _wait

pytestmark = pytest.mark.peer
ML = mavutil.mavlink


def _conn(port: int, key: bytes | None = None, sysid: int = 255):
    m = mavutil.mavlink_connection(f"udpout:127.0.0.1:{port}", source_system=sysid, source_component=190,
                                   dialect="common")
    if key is not None:
        m.setup_signing(key, sign_outgoing=True)  # pymavlink's own signing
    return m


def _hello(m, timeout_s: float = 10.0):
    deadline = time.monotonic() + timeout_s
    while time.monotonic() < deadline:
        m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
        hb = m.recv_match(type="HEARTBEAT", blocking=True, timeout=0.5)
        if hb is not None and hb.get_srcComponent() == 1:
            m.target_system, m.target_component = hb.get_srcSystem(), 1
            return hb
    raise AssertionError("no heartbeat from the vehicle")


def _arm_frame(m, p1: float = 1.0) -> bytes:
    msg = m.mav.command_long_encode(m.target_system, 1, ML.MAV_CMD_COMPONENT_ARM_DISARM, 0, p1, *([math.nan] * 6))
    return bytes(msg.pack(m.mav))


def _armed(m) -> bool:
    hb = _wait(m, "HEARTBEAT", 3.0, lambda h: h.get_srcComponent() == 1)
    assert hb is not None
    return bool(hb.base_mode & ML.MAV_MODE_FLAG_SAFETY_ARMED)


def _replay(port: int, frame: bytes) -> None:
    s = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
    s.sendto(frame, ("127.0.0.1", port))
    s.close()


# ------------------------------------------------------------------ signing, pymavlink
def test_pymavlink_signing_unsigned_refused_signed_accepted_replay_and_restart(tmp_path):
    key_file = tmp_path / "key.hex"
    new_key_file(key_file)
    assert (key_file.stat().st_mode & 0o777) == 0o600
    key = load_key(key_file)
    d = DaemonProcess(20, "5", state_dir=tmp_path / "state", extra=["--signing-key", str(key_file)]).start()
    try:
        m = _conn(d.gcs_port, key)
        _hello(m)
        assert m.mav.signing.goodsig_count > 0 and m.mav.signing.badsig_count == 0  # the vehicle signs
        u = _conn(d.gcs_port)  # no key
        _hello(u)  # reading telemetry stays open
        u.write(_arm_frame(u))
        assert _wait(u, "COMMAND_ACK", 2.0) is None  # dropped: no ACK at all
        assert not _armed(m)
        frame = _arm_frame(m)
        m.write(frame)
        ack = _wait(m, "COMMAND_ACK", 3.0)
        assert ack is not None and ack.result == ML.MAV_RESULT_ACCEPTED
        m.write(_arm_frame(m, 0.0))
        assert _wait(m, "COMMAND_ACK", 3.0).result == ML.MAV_RESULT_ACCEPTED
        _replay(d.gcs_port, frame)  # the captured signed arm, from another address
        time.sleep(0.5)
        assert not _armed(m)
        d.stop(sig=signal.SIGKILL)  # the harshest restart: no clean save
        d.start()
        _replay(d.gcs_port, frame)
        m2 = _conn(d.gcs_port, key, sysid=254)
        _hello(m2)
        time.sleep(0.3)
        assert not _armed(m2)  # the window stayed closed across the restart
        m2.write(_arm_frame(m2))
        ack = _wait(m2, "COMMAND_ACK", 3.0)
        assert ack is not None and ack.result == ML.MAV_RESULT_ACCEPTED
        m2.write(_arm_frame(m2, 0.0))
        # the project's mission client: signed, it uploads; unsigned, its upload is dropped
        from mission.client import ClientError, download, upload

        asyncio.run(upload("127.0.0.1", d.api_port, ITEMS[:4], timeout_s=10.0, signing_key=key))
        assert asyncio.run(download("127.0.0.1", d.api_port, timeout_s=10.0, signing_key=key)) == ITEMS[:4]
        with pytest.raises(ClientError, match="no answer"):
            asyncio.run(upload("127.0.0.1", d.api_port, ITEMS[:2], timeout_s=10.0))
        assert asyncio.run(download("127.0.0.1", d.api_port, timeout_s=10.0)) == ITEMS[:4]  # reading is open
    finally:
        d.stop()
    assert "Traceback" not in "".join(d.output)


def test_mavproxy_signing_key_passphrase(tmp_path):
    import hashlib

    import pexpect  # the test extra installs it: a missing client fails

    from .test_mavproxy_peer import _mavproxy

    key_file = tmp_path / "key.hex"
    write_key(key_file, hashlib.sha256(b"correct-horse-battery").digest(), exclusive=True)  # quadsitl key new --passphrase
    with DaemonProcess(21, "5", extra=["--signing-key", str(key_file)]) as d:
        child = pexpect.spawn(
            _mavproxy(),
            [f"--master=udpout:127.0.0.1:{d.gcs_port}", "--no-state", "--target-system", str(d.sysid),
             "--default-modules=arm,signing,cmdlong"],
            encoding="utf-8", timeout=30, cwd=str(tmp_path), dimensions=(50, 200),
        )
        try:
            child.expect(r"Detected vehicle \d+:1", timeout=30)
            child.sendline("arm throttle")  # unsigned: dropped, so no ACK
            with pytest.raises(pexpect.TIMEOUT):
                child.expect(r"Got COMMAND_ACK: COMPONENT_ARM_DISARM", timeout=3)
            child.sendline("signing key correct-horse-battery")
            time.sleep(1.0)
            child.sendline("arm throttle")
            child.expect(r"Got COMMAND_ACK: COMPONENT_ARM_DISARM: (\w+)", timeout=10)
            assert child.match.group(1) == "ACCEPTED"
            child.sendline("signing setup staple-second")  # SETUP_SIGNING on the signed link: a new key
            time.sleep(1.5)
            child.sendline("disarm")
            child.expect(r"Got COMMAND_ACK: COMPONENT_ARM_DISARM: (\w+)", timeout=10)
            assert child.match.group(1) == "ACCEPTED"  # both sides now sign with the new key
            assert load_key(key_file) == hashlib.sha256(b"staple-second").digest()  # and it was kept
        finally:
            child.terminate(force=True)


# ------------------------------------------------------------------ no reflection, no amplification
@pytest.fixture(scope="module")
def plain():
    """A vehicle with no key and no state, at --speed 1: the probes and the lossy relay share it
    (one daemon start less; neither changes what the other sees)."""
    d = DaemonProcess(24, "1").start()
    yield d
    assert d.stop() == 0, "".join(d.output)


def test_unadmitted_sources_get_back_no_more_than_they_sent(plain):
    d = plain
    probe = _conn(d.gcs_port)
    req = bytes(probe.mav.param_request_list_encode(d.sysid, 1).pack(probe.mav))
    # the three probes at once, each from its own fresh address, over one 2 s window
    one, back, oversized = bytes_back_each(d.gcs_port, [[b"\x00"], [req], [b"\xfd" + bytes(64_999)]], 2.0)
    assert one == 0
    assert back <= len(req), (back, len(req))
    assert oversized == 0  # oversized: dropped undecoded
    hb = bytes(probe.mav.heartbeat_encode(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0).pack(probe.mav))
    assert bytes_back(d.gcs_port, [hb], 1.5, enough=1000) > 1000  # admitted by its HEARTBEAT: telemetry flows


# ------------------------------------------------------------------ durable before acknowledged
ITEMS = tuple(MissionItem(seq=i, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_WAYPOINT, param1=0.0,
                          x=473977420 + 40 * i, y=85455940 + 25 * i, z=5.0 + i) for i in range(12))


def _param(m, name: str):
    m.mav.param_request_read_send(m.target_system, 1, name.encode(), -1)
    return _wait(m, "PARAM_VALUE", 3.0, lambda p: p.param_id == name)


def test_kill_9_right_after_each_echo_or_ack_keeps_what_was_acknowledged(tmp_path):
    # one pass over every kind of acknowledgement, each followed at once by kill -9 (it was two
    # rounds of the same three kills: 7 daemon starts, now 5): a parameter's echo, a first
    # mission's ACK, a second (replacing) mission's ACK with a second parameter value set
    # before it, and a clear's ACK
    from mission.client import clear, download, upload

    state = tmp_path / "state"
    d = DaemonProcess(23, "5", state_dir=state).start()

    def param_set(value: float) -> None:
        m = _conn(d.api_port)
        _hello(m)
        m.mav.param_set_send(m.target_system, 1, b"MPC_XY_CRUISE", value, ML.MAV_PARAM_TYPE_REAL32)
        echo = _wait(m, "PARAM_VALUE", 3.0, lambda p: p.param_id == "MPC_XY_CRUISE" and abs(p.param_value - value) < 1e-6)
        assert echo is not None

    def param_kept() -> float:
        m = _conn(d.api_port)
        _hello(m)
        return _param(m, "MPC_XY_CRUISE").param_value

    def kill_9_and_start() -> None:
        d.stop(sig=signal.SIGKILL)
        d.start()

    try:
        param_set(3.25)
        kill_9_and_start()  # at once after the echo
        assert param_kept() == pytest.approx(3.25)
        asyncio.run(upload("127.0.0.1", d.api_port, ITEMS[:6], timeout_s=10.0))
        kill_9_and_start()  # at once after the final MISSION_ACK
        assert asyncio.run(download("127.0.0.1", d.api_port, timeout_s=10.0)) == ITEMS[:6]
        param_set(4.25)  # a stored value replaced
        asyncio.run(upload("127.0.0.1", d.api_port, ITEMS[:9], timeout_s=10.0))  # a stored mission replaced
        kill_9_and_start()  # at once after the final MISSION_ACK
        assert asyncio.run(download("127.0.0.1", d.api_port, timeout_s=10.0)) == ITEMS[:9]
        assert param_kept() == pytest.approx(4.25)
        asyncio.run(clear("127.0.0.1", d.api_port, timeout_s=10.0))
        kill_9_and_start()  # at once after the clear's ACK
        assert asyncio.run(download("127.0.0.1", d.api_port, timeout_s=10.0)) == ()
    finally:
        d.stop()


# ------------------------------------------------------------------ the mission client under loss
class LossyRelay:
    """A UDP relay between one client and the vehicle dropping ``loss`` of datagrams each way."""

    def __init__(self, vehicle_port: int, loss: float, seed: int) -> None:
        self.vehicle = ("127.0.0.1", vehicle_port)
        self.loss = loss
        self.rng = random.Random(seed)
        self.front = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.front.bind(("127.0.0.1", 0))
        self.back = socket.socket(socket.AF_INET, socket.SOCK_DGRAM)
        self.back.bind(("127.0.0.1", 0))
        self.port = self.front.getsockname()[1]
        self.client = None
        self.dropped = self.passed = 0
        self._stop = threading.Event()
        self._threads = [threading.Thread(target=self._pump, args=(self.front, True), daemon=True),
                         threading.Thread(target=self._pump, args=(self.back, False), daemon=True)]

    def _pump(self, sock, from_client: bool) -> None:
        sock.settimeout(0.1)
        while not self._stop.is_set():
            try:
                data, addr = sock.recvfrom(65536)
            except TimeoutError:
                continue
            except OSError:
                return
            if from_client:
                self.client = addr
            if self.rng.random() < self.loss:
                self.dropped += 1
                continue
            self.passed += 1
            if from_client:
                self.back.sendto(data, self.vehicle)
            elif self.client is not None:
                self.front.sendto(data, self.client)

    def __enter__(self) -> LossyRelay:
        for t in self._threads:
            t.start()
        return self

    def __exit__(self, *exc) -> None:
        self._stop.set()
        for t in self._threads:
            t.join(2.0)
        self.front.close()
        self.back.close()


def test_mission_client_uploads_and_downloads_20_items_through_30_percent_loss(plain):
    # 20 items over real UDP (it was 100, then 40: 27 s of the suite, each lost datagram costing
    # a 250 ms retry): every item's request and reply still meets the loss each way, so the
    # retries happen many times over; that every kind of loss is recovered from (a lost count,
    # request, item or ACK) is shown deterministically by tests/mission/test_client_protocol.py,
    # 100 items both ways at 30 % loss on 5 seeds. The loss here is drawn from a fixed seed.
    from mission.client import download, upload
    from mission.formats.common import renumber

    items = tuple(renumber([MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_WAYPOINT,
                                        x=473977420 + 30 * i, y=85455940 + 20 * (i % 9), z=5.0 + i % 4)
                            for i in range(20)]))
    with LossyRelay(plain.api_port, 0.3, seed=13) as relay:
        asyncio.run(upload("127.0.0.1", relay.port, items, timeout_s=10.0))
        assert asyncio.run(download("127.0.0.1", relay.port, timeout_s=10.0)) == items
        assert relay.dropped > 20  # the loss was real: about 0.3 of the 2 × 2 × 20 datagrams at least
