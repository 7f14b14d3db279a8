"""The ground-side transfers against the vehicle's real mission server, in memory (no sockets).

Both ends are wired through MAVLink 2 bytes (pack → parse), with seeded datagram loss.
"""

from __future__ import annotations

import numpy as np
import pytest
from pymavlink.dialects.v20 import common as mav

from mission.client.protocol import Clear, Download, Upload
from mission.formats.common import renumber
from mission.mavlink_items import Cmd, Frame, MissionItem, MissionResult
from quadsitl.link.mission import MissionServer

SQUARE = renumber([
    MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_TAKEOFF, z=5.0),
    *[MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_WAYPOINT, param1=0.5,
                  x=473977418 + dx, y=85455939 + dy, z=5.0)
      for dx, dy in ((900, 0), (900, 1300), (0, 1300), (0, 0))],
    MissionItem(seq=0, frame=Frame.MISSION, command=Cmd.NAV_LAND),
])


class Pair:
    """Client transfer ↔ vehicle MissionServer, stepping a shared clock; drops with ``loss``."""

    def __init__(self, loss: float = 0.0, seed: int = 3) -> None:
        self.gcs = mav.MAVLink(None, srcSystem=254, srcComponent=190)
        self.veh = mav.MAVLink(None, srcSystem=1, srcComponent=1)
        self.texts: list[str] = []
        self.server = MissionServer(on_accept=lambda items, t: None, on_set_current=lambda s, t: True,
                                    time_scale=lambda: 1.0, say=lambda sev, text: self.texts.append(text))
        self.rng = np.random.default_rng(seed)
        self.loss = loss

    def _carry(self, msgs, src, dst) -> list:
        out = []
        for m in msgs:
            if self.rng.random() < self.loss:
                continue
            out += dst.parse_buffer(m.pack(src)) or []
        return out

    def run(self, transfer, max_s: float = 60.0):
        t = 0.0
        to_vehicle = self._carry(transfer.start(t), self.gcs, self.veh)
        while not transfer.done and t < max_s:
            t += 0.01
            to_gcs = []
            for m in to_vehicle:
                to_gcs += self.server.on_message(m, int(t * 1e6))
            to_gcs += self.server.on_tick(int(t * 1e6))
            for text in self.texts:
                to_gcs.append(mav.MAVLink_statustext_message(mav.MAV_SEVERITY_WARNING, text.encode()[:50]))
            self.texts.clear()
            to_vehicle = []
            for m in self._carry(to_gcs, self.veh, self.gcs):
                to_vehicle += transfer.on_message(m, t)
            to_vehicle += transfer.on_tick(t)
            to_vehicle = self._carry(to_vehicle, self.gcs, self.veh)
        return transfer


TARGET = (1, 1)


@pytest.mark.parametrize("loss", [0.0, 0.3])
def test_upload_then_download_returns_the_same_items(loss):
    pair = Pair(loss=loss)
    up = pair.run(Upload(target=TARGET, items=SQUARE))
    assert up.ok, up.error
    assert pair.server.items == SQUARE
    down = pair.run(Download(target=TARGET))
    assert down.ok, down.error
    assert tuple(down.items) == SQUARE


def test_refused_item_names_the_item_and_the_result():
    bad = list(SQUARE)
    bad[3] = MissionItem(seq=3, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=17, x=1, y=1, z=5.0)  # LOITER_UNLIM
    pair = Pair()
    pair.server.items = SQUARE[:2]
    up = pair.run(Upload(target=TARGET, items=tuple(bad)))
    assert not up.ok and up.result == MissionResult.UNSUPPORTED
    assert "item 3" in up.error and "UNSUPPORTED" in up.error
    assert pair.server.items == SQUARE[:2]  # the old mission is kept


def test_clear_and_empty_download():
    pair = Pair()
    pair.server.items = SQUARE
    assert pair.run(Clear(target=TARGET)).ok
    down = pair.run(Download(target=TARGET))
    assert down.ok and down.items == [] and down.count == 0


def test_silent_vehicle_fails_after_bounded_retries():
    class Deaf(Pair):
        def _carry(self, msgs, src, dst):
            return []

    up = Deaf().run(Upload(target=TARGET, items=SQUARE, retry_s=0.5, max_retries=4), max_s=10.0)
    assert up.done and not up.ok and "no answer" in up.error


class Chatty(Pair):
    """The vehicle also streams telemetry and answers another ground station, as a real one does
    (its replies reach every peer): none of it may restart the client's retry timer."""

    def __init__(self, loss: float, seed: int) -> None:
        super().__init__(loss=loss, seed=seed)
        self.server.on_tick = self._chatter(self.server.on_tick)

    @staticmethod
    def _chatter(tick):
        def on_tick(t_us):
            return [*tick(t_us), mav.MAVLink_heartbeat_message(2, 12, 0, 0, 3, 3),
                    mav.MAVLink_mission_request_int_message(250, 190, 0, 0),
                    mav.MAVLink_mission_count_message(250, 190, 7, 0)]
        return on_tick


def _hundred():
    return renumber([MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_WAYPOINT, param1=0.5,
                                 x=473977418 + 50 * i, y=85455939 + 30 * (i % 7), z=5.0 + i % 3) for i in range(100)])


@pytest.mark.parametrize("seed", range(5))
def test_hundred_items_both_ways_at_30_percent_loss_among_telemetry(seed):
    items = _hundred()
    pair = Chatty(loss=0.3, seed=seed)
    up = pair.run(Upload(target=TARGET, items=items), max_s=300.0)
    assert up.ok, up.error
    assert pair.server.items == items
    down = pair.run(Download(target=TARGET), max_s=300.0)
    assert down.ok, down.error
    assert tuple(down.items) == items


def test_telemetry_does_not_keep_a_dead_transfer_alive():
    pair = Chatty(loss=0.0, seed=0)
    pair.server.on_message = lambda m, t: []  # the vehicle answers nothing of the transfer
    down = pair.run(Download(target=TARGET), max_s=60.0)
    assert down.done and not down.ok and "retries" in down.error
