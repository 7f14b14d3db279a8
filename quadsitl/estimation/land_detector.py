"""Ground contact and landing from what the stack knows: the estimate and its own thrust.

After PX4's multicopter land detector (``MulticopterLandDetector``), in three stages, each
held for a while before the next is believed:

- *ground contact*: the estimated vertical speed stays under ``vz_max_m_s`` while the
  commanded collective thrust is low (under ``low_thrust_frac`` of hover): the vehicle asks
  to go down and does not;
- *maybe landed*: contact, and neither moving sideways (``vxy_max_m_s``, when the estimate
  has a position) nor rotating (``rot_max_rad_s``);
- *landed*: maybe landed for ``landed_s``.

The vehicle counts as landed while its rotors are not commanded (disarmed, or armed but not
flying yet), as PX4's detector does when disarmed. It leaves the ground when the thrust rises
past ``takeoff_thrust_frac`` of hover or it climbs faster than ``vz_max_m_s``.

Pure: ``update(t_us, est, thrust_n, flying)`` returns whether the vehicle is on the ground.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from quadsitl.estimation.estimate import StateEstimate


@dataclass(frozen=True, slots=True, kw_only=True)
class LandDetectorConfig:
    hover_thrust_n: float
    vz_max_m_s: float = 0.25  # PX4 LNDMC_Z_VEL_MAX
    vxy_max_m_s: float = 1.5  # PX4 LNDMC_XY_VEL_MAX
    rot_max_rad_s: float = math.radians(20.0)  # PX4 LNDMC_ROT_MAX
    low_thrust_frac: float = 0.3  # of hover: the vehicle no longer carries its weight
    takeoff_thrust_frac: float = 0.9  # of hover: lifting off
    contact_s: float = 0.1
    maybe_s: float = 0.1
    landed_s: float = 0.1


class LandDetector:
    def __init__(self, cfg: LandDetectorConfig) -> None:
        self.cfg = cfg
        self.landed = True
        self.ground_contact = True
        self.maybe_landed = True
        self._contact_since: int | None = None
        self._maybe_since: int | None = None
        self._landed_since: int | None = None

    def update(self, t_us: int, est: StateEstimate | None, thrust_n: float, flying: bool) -> bool:
        c = self.cfg
        if not flying or est is None:
            self.landed = self.ground_contact = self.maybe_landed = True
            self._contact_since = self._maybe_since = self._landed_since = None
            return self.landed
        vx, vy, vz = est.vel_ned_m_s
        low_thrust = thrust_n < c.low_thrust_frac * c.hover_thrust_n
        if self.landed:
            if thrust_n > c.takeoff_thrust_frac * c.hover_thrust_n or -vz > c.vz_max_m_s:
                self.landed = self.ground_contact = self.maybe_landed = False
                self._contact_since = self._maybe_since = self._landed_since = None
            return self.landed
        contact = abs(vz) < c.vz_max_m_s and low_thrust
        still = not est.position_valid or math.hypot(vx, vy) < c.vxy_max_m_s
        w = est.rate_frd_rad_s
        rotating = math.sqrt(w[0] * w[0] + w[1] * w[1] + w[2] * w[2]) > c.rot_max_rad_s
        self.ground_contact, self._contact_since = _held(contact, t_us, self._contact_since, c.contact_s)
        self.maybe_landed, self._maybe_since = _held(self.ground_contact and still and not rotating, t_us,
                                                     self._maybe_since, c.maybe_s)
        self.landed, self._landed_since = _held(self.maybe_landed, t_us, self._landed_since, c.landed_s)
        return self.landed


def _held(cond: bool, t_us: int, since: int | None, hold_s: float) -> tuple[bool, int | None]:
    """(``cond`` has held for ``hold_s``, since when it holds)."""
    if not cond:
        return False, None
    if since is None:
        since = t_us
    return (t_us - since) * 1e-6 >= hold_s, since
