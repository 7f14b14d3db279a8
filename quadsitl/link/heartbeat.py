"""Heartbeat service: who is out there, and the GCS proof of life for the commander.

The vehicle's own HEARTBEAT (1 Hz, PX4 quadrotor, PX4 custom mode) is a stream of
``link.streams`` (its rate obeys SET_MESSAGE_INTERVAL like any other). This service reads
the peers' heartbeats: a GCS heartbeat (MAV_TYPE_GCS) feeds the commander's data-link loss
timer; every peer's (system, component, type, autopilot) and last time heard are kept for
diagnostics.
"""

from __future__ import annotations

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


class HeartbeatService:
    def __init__(self, commander: Commander) -> None:
        self.commander = commander
        self.peers: dict[tuple[int, int], Peer] = {}

    def on_message(self, msg, t_us: int) -> list[M.MAVLink_message]:
        if msg.get_type() != "HEARTBEAT":
            return []
        key = (msg.get_srcSystem(), msg.get_srcComponent())
        peer = self.peers.get(key)
        if peer is None:
            peer = self.peers[key] = Peer(key[0], key[1], msg.type, msg.autopilot, t_us)
        peer.last_t_us = t_us
        peer.count += 1
        if msg.type == M.MAV_TYPE_GCS:
            self.commander.on_gcs_heartbeat(t_us)
        return []

    def on_tick(self, t_us: int) -> list[M.MAVLink_message]:
        return []  # the vehicle's heartbeat is the HEARTBEAT stream
