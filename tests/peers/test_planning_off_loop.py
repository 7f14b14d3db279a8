"""Issue 17: planning never blocks the loop, and what cannot be flown is refused at upload.

A real pymavlink client uploads a 500-item mission (a take-off, then random waypoints in a
100 m square) to ``quadsitl up --speed 1``; the vehicle plans it in its worker while the loop
keeps its rate, acknowledges it, and flies it when started. Measured over the upload, the
planning and the first seconds of the mission: heartbeat gaps under 1.1 s, and no chunk of
the loop costing its thread 5 ms of CPU or more, as the vehicle reports it (SYS_STATUS
errors_count3: the loop thread's CPU ms on its costliest chunk of the last second; a chunk
is 10 ms of simulated time at --speed 1). A plan made or unpickled on the loop would cost it
hundreds of ms. The loop's lateness (errors_count1/2, wall time) is the machine's as much as
the loop's, so a loaded machine makes it late with no planning at all: it is reported in the
failure message here, and measured by ``bench/bench_planning.py --daemon``.
Then an upload with a waypoint after a LAND is refused (MISSION_ACK INVALID, a STATUSTEXT
naming the item) and the 500-item mission is still the one stored.
"""

from __future__ import annotations

import random
import time

from pymavlink.dialects.v20 import common as ML

from .daemon_proc import DaemonProcess
from .test_pymavlink_peer import connect

N_ITEMS = 500


def _items(n: int, seed: int = 17) -> list[tuple[int, int, int, int, float]]:
    """(frame, command, x, y, z): a take-off to 10 m, then n − 1 waypoints (LOCAL_NED)."""
    rng = random.Random(seed)
    out = [(ML.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, ML.MAV_CMD_NAV_TAKEOFF, 0, 0, 10.0)]
    for _ in range(n - 1):
        out.append((ML.MAV_FRAME_LOCAL_NED, ML.MAV_CMD_NAV_WAYPOINT, int(rng.uniform(-50, 50) * 1e4),
                    int(rng.uniform(-50, 50) * 1e4), -rng.uniform(5.0, 20.0)))
    return out


class Watch:
    """Everything the vehicle sends, read while the test waits: heartbeat gaps, SYS_STATUS."""

    def __init__(self, m) -> None:
        self.m = m
        self.last_hb: float | None = None
        self.max_gap_s = 0.0
        self.misses_at_boot: int | None = None
        self.misses = 0  # since the first SYS_STATUS seen after ``reset``
        self.max_late_ms = 0
        self.max_chunk_cpu_ms = 0
        self.sys_status_seen = 0
        self.texts: list[str] = []
        self._gcs_hb = 0.0
        self._last_item_s = 0.0
        self.ack_wait_s = 0.0  # from the last item to the final ACK: the vehicle's check

    def recv(self, kind=None, timeout_s: float = 0.3):
        m = self.m
        deadline = time.monotonic() + timeout_s
        while True:
            now = time.monotonic()
            if now - self._gcs_hb > 0.5:  # a ground station's heartbeat: the link stays alive
                m.mav.heartbeat_send(ML.MAV_TYPE_GCS, ML.MAV_AUTOPILOT_INVALID, 0, 0, 0)
                self._gcs_hb = now
            msg = m.recv_match(blocking=True, timeout=max(0.0, min(0.1, deadline - now)))
            if msg is not None:
                t = msg.get_type()
                if t == "HEARTBEAT" and msg.get_srcComponent() == 1:
                    now = time.monotonic()
                    if self.last_hb is not None:
                        self.max_gap_s = max(self.max_gap_s, now - self.last_hb)
                    self.last_hb = now
                elif t == "SYS_STATUS":
                    if self.misses_at_boot is None:
                        self.misses_at_boot = msg.errors_count1
                    self.misses = max(self.misses, msg.errors_count1 - self.misses_at_boot)
                    self.max_late_ms = max(self.max_late_ms, msg.errors_count2)
                    self.max_chunk_cpu_ms = max(self.max_chunk_cpu_ms, msg.errors_count3)
                    self.sys_status_seen += 1
                elif t == "STATUSTEXT":
                    self.texts.append(msg.text)
                if kind is None or t in kind:
                    return msg
            if time.monotonic() >= deadline:
                return None

    def reset(self) -> None:
        """Measure from now on."""
        self.misses_at_boot = None
        self.misses = self.max_late_ms = self.max_chunk_cpu_ms = self.sys_status_seen = 0
        self.max_gap_s = 0.0

    def upload(self, items, timeout_s: float = 30.0) -> int:
        """The mission protocol, as a ground station runs it; returns the MISSION_ACK type."""
        m = self.m
        m.mav.mission_count_send(m.target_system, 1, len(items), 0)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            msg = self.recv(("MISSION_REQUEST_INT", "MISSION_REQUEST", "MISSION_ACK"), 1.0)
            if msg is None:
                continue
            if msg.get_type() == "MISSION_ACK":
                self.ack_wait_s = time.monotonic() - self._last_item_s
                return msg.type
            frame, cmd, x, y, z = items[msg.seq]
            m.mav.mission_item_int_send(m.target_system, 1, msg.seq, frame, cmd, int(msg.seq == 0), 1,
                                        0, 0, 0, float("nan"), x, y, z, 0)
            if msg.seq == len(items) - 1:
                self._last_item_s = time.monotonic()
                # the last item sent twice, as a client does whose ACK is late: handled once
                m.mav.mission_item_int_send(m.target_system, 1, msg.seq, frame, cmd, 0, 1,
                                            0, 0, 0, float("nan"), x, y, z, 0)
        raise AssertionError("no MISSION_ACK")

    def command(self, cmd: int, *params: float, timeout_s: float = 5.0):
        m = self.m
        p = list(params) + [0.0] * (7 - len(params))
        m.mav.command_long_send(m.target_system, 1, cmd, 0, *p)
        deadline = time.monotonic() + timeout_s
        while time.monotonic() < deadline:
            ack = self.recv(("COMMAND_ACK",), 0.5)
            if ack is not None and ack.command == cmd:
                return ack.result
        return None

    @classmethod
    def settled(cls, d: DaemonProcess) -> Watch:
        """Connected to ``d``'s GCS link with SYS_STATUS at 2 Hz, after 3 s for the vehicle to
        settle (its estimator converges), measuring from then on."""
        m = connect(d.gcs_port, d.sysid)
        w = cls(m)
        m.mav.command_long_send(m.target_system, 1, ML.MAV_CMD_SET_MESSAGE_INTERVAL, 0,
                                ML.MAVLINK_MSG_ID_SYS_STATUS, 500_000, 0, 0, 0, 0, 0)
        w.watch(3.0)
        w.reset()
        return w

    def arm_and_start(self) -> tuple[int | None, int | None]:
        """Arm (retried while the vehicle is not ready yet), then MAV_CMD_MISSION_START."""
        result = None
        for _ in range(20):
            result = self.command(ML.MAV_CMD_COMPONENT_ARM_DISARM, 1.0)
            if result == ML.MAV_RESULT_ACCEPTED:
                break
            self.watch(0.5)
        return result, self.command(ML.MAV_CMD_MISSION_START, 0, 0)

    def watch(self, seconds: float) -> None:
        end = time.monotonic() + seconds
        while time.monotonic() < end:
            self.recv(None, end - time.monotonic())


def test_500_items_planned_off_the_loop_and_an_unflyable_upload_refused():
    d = DaemonProcess(27, "1").start()
    try:
        w = Watch.settled(d)
        items = _items(N_ITEMS)
        assert w.upload(items) == ML.MAV_MISSION_ACCEPTED
        armed, started = w.arm_and_start()
        assert armed == ML.MAV_RESULT_ACCEPTED and started == ML.MAV_RESULT_ACCEPTED, w.texts
        w.watch(12.0)  # the climb, the plan's start, the first waypoints
        assert "Mode mission" in w.texts, w.texts
        assert not any("not flyable" in t or "planner failed" in t for t in w.texts), w.texts
        assert w.max_gap_s < 1.1, (w.max_gap_s, w.texts)
        assert w.sys_status_seen >= 20, w.sys_status_seen  # 2 Hz over the ~15 s measured
        assert w.max_chunk_cpu_ms < 5, (w.max_chunk_cpu_ms, w.misses, w.max_late_ms, w.texts)
        # an upload with a waypoint after LAND: refused, the 500 items kept
        bad = [items[0], (ML.MAV_FRAME_GLOBAL_RELATIVE_ALT_INT, ML.MAV_CMD_NAV_LAND, 0, 0, 0.0), items[1]]
        w.texts.clear()
        assert w.upload(bad) == ML.MAV_MISSION_INVALID
        w.watch(0.5)
        assert any("item 2" in t and "landing" in t for t in w.texts), w.texts
        w.m.mav.mission_request_list_send(w.m.target_system, 1, 0)
        count = w.recv(("MISSION_COUNT",), 3.0)
        assert count is not None and count.count == N_ITEMS
    finally:
        assert d.stop() == 0, "".join(d.output)
