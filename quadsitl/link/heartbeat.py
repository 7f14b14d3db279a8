"""Heartbeat service: who is out there, and the GCS proof of life for the commander.

The vehicle's own HEARTBEAT (1 Hz, PX4 quadrotor, PX4 custom mode) is a stream of
``link.streams`` (its rate obeys SET_MESSAGE_INTERVAL like any other). This service reads
the peers' heartbeats: a GCS heartbeat (MAV_TYPE_GCS) from the ground station in control
(``feeds_link``, decided by the link core) feeds the commander's data-link loss timer; every peer's (system, component, type, autopilot) and last time heard are kept for
diagnostics.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass

from quadsitl.commander.commander import Commander
from quadsitl.link.codec import M


@dataclass(slots=True)
class Peer:
    system: int
    component: int
    type: int
    autopilot: int
    last_t_us: int
    count: int = 0


MAX_PEERS = 64


class HeartbeatService:
    def __init__(self, commander: Commander, feeds_link: Callable[[object], bool] = lambda msg: True) -> None:
        self.commander = commander
        self.feeds_link = feeds_link
        self.peers: dict[tuple[int, int], Peer] = {}

    def on_message(self, msg, t_us: int) -> list[M.MAVLink_message]:
        if msg.get_type() != "HEARTBEAT":
            return []
        key = (msg.get_srcSystem(), msg.get_srcComponent())
        peer = self.peers.get(key)
        if peer is None:
            if len(self.peers) >= MAX_PEERS:  # bounded: the longest silent goes
                del self.peers[min(self.peers, key=lambda k: self.peers[k].last_t_us)]
            peer = self.peers[key] = Peer(key[0], key[1], msg.type, msg.autopilot, t_us)
        peer.last_t_us = t_us
        peer.count += 1
        if msg.type == M.MAV_TYPE_GCS and self.feeds_link(msg):
            self.commander.on_gcs_heartbeat(t_us)
        return []

    def on_tick(self, t_us: int) -> list[M.MAVLink_message]:
        return []  # the vehicle's heartbeat is the HEARTBEAT stream
