"""In-memory wiring for link tests: the vehicle's LinkCore and a pymavlink client, no sockets.

The vehicle side is the real LinkCore over a real Commander and ParamTable; its state
estimate is a vehicle at rest at home, with every sensor present and healthy (the tests
here are about the protocol, the flying is tested elsewhere).
"""

from __future__ import annotations

from dataclasses import dataclass, field

from pymavlink.dialects.v20 import common as M

from firmware_sim.bus import SensorId, SensorStatus
from firmware_sim.profile import load_vehicle_profile
from mission.flat_reference import FlatReference
from mission.geo import GeoPoint
from quadsitl.commander.commander import Commander
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.link.core import LinkCore
from quadsitl.params import ParamTable
from quadsitl.runtime.vehicle_model import vehicle_model_from_profile

MODEL = vehicle_model_from_profile(load_vehicle_profile("iris"))
HOME = GeoPoint(lat_deg=47.397742, lon_deg=8.545594, alt_amsl_m=488.0)


def rest_estimate(t_us: int = 0, pos=(0.0, 0.0, 0.0)) -> StateEstimate:
    return StateEstimate(
        t_us=t_us, pos_ned_m=pos, vel_ned_m_s=(0.0, 0.0, 0.0), q_ned_frd=(1.0, 0.0, 0.0, 0.0),
        rate_frd_rad_s=(0.0, 0.0, 0.0), yaw_rad=0.0, pos_meas_ned_m=pos, pos_meas_t_us=t_us,
        heading_meas_rad=0.0, attitude_valid=True, position_valid=True,
    )


ALL = frozenset(SensorId)


@dataclass
class HandVehicle:
    """The VehicleView the daemon provides, filled by hand."""

    commander: Commander
    home: GeoPoint = HOME
    t_us: int = 0
    estimate: StateEstimate | None = None
    target: FlatReference | None = None
    sensor_status: SensorStatus | None = field(default_factory=lambda: SensorStatus(present=ALL, healthy=ALL))
    on_ground: bool = True
    tracking_error_m: float = 0.0
    controller: str | None = None
    load: float = 0.25


class Wire:
    """A LinkCore and a client (sysid 255, compid 190) exchanging bytes in memory."""

    def __init__(self, *, system_id: int = 1, **link_options) -> None:
        self.params = ParamTable()
        self.commander = Commander(self.params, HOME, model=MODEL)
        self.vehicle = HandVehicle(self.commander, estimate=rest_estimate())
        self.stored: list[tuple] = []
        self.link = LinkCore(self.vehicle, self.params, system_id=system_id,
                             on_mission=self.stored.append, **link_options)
        self.client = M.MAVLink(None, srcSystem=255, srcComponent=190)
        self.client.robust_parsing = True
        self.t_us = 0
        self.inbox: list = []
        self.update()

    def update(self) -> None:
        v = self.vehicle
        v.t_us = self.t_us
        v.estimate = rest_estimate(self.t_us, v.estimate.pos_ned_m if v.estimate else (0.0, 0.0, 0.0))
        self.commander.update(self.t_us, v.estimate, v.on_ground, v.sensor_status, 0.0)

    def _take(self, datagrams: list[bytes]) -> list:
        out = []
        for d in datagrams:
            out += [m for m in (self.client.parse_buffer(d) or []) if not isinstance(m, M.MAVLink_bad_data)]
        self.inbox += out
        return out

    def send(self, msg, *, client=None, source=None) -> list:
        """``msg`` packed by ``client`` (default the Wire's own), from address ``source``."""
        client = client or self.client
        data = msg.pack(client)
        client.seq = (client.seq + 1) % 256
        return self._take(self.link.receive(bytes(data), self.t_us, source))

    def send_raw(self, data: bytes, source=None) -> list:
        return self._take(self.link.receive(data, self.t_us, source))

    def advance(self, dt_s: float, step_s: float = 0.01) -> list:
        out = []
        end = self.t_us + int(dt_s * 1e6)
        while self.t_us < end:
            self.t_us += int(step_s * 1e6)
            self.update()
            out += self._take(self.link.tick(self.t_us))
        return out


def of_type(msgs, kind: str) -> list:
    return [m for m in msgs if m.get_type() == kind]
