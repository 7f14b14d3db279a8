"""The failsafe monitor: GCS and offboard link loss, geofence, battery, position loss.

A plain object owning its timers and latches, on simulated time; link timers are scaled by
``time_scale`` (simulated seconds per wall second, see commander.py), because the peers'
heartbeats come at wall-clock rates. Each check returns the ``Reaction`` it asks for (or
None) and queues its STATUSTEXT; the commander decides and changes the mode
(``Commander._failsafe``), so a failsafe's mode change is read there.

Position loss (the estimate's ``position_valid`` false: no fix for the estimator's timeout, no
other source), as PX4's failsafe without RC: every mode but Land needs a position, so the
vehicle leaves it for a descent straight down at ``MPC_LAND_SPEED`` (PX4's Descend, which a
ground station sees as AUTO.LAND), with a CRITICAL STATUSTEXT. That descent is flown by the
baseline PID, whose horizontal loops hold the vehicle level without a fix (GPI and TFL need
position feedback); modes that need a position are refused until it is back.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

from quadsitl.commander.state import Event, Severity, StatusText
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.params import ParamTable


@dataclass(frozen=True, slots=True)
class Reaction:
    action: int  # 0 none, 1 hold, 2 return, 3 land (NAV_DLL_ACT's values)
    why: str


class FailsafeMonitor:
    def __init__(self, params: ParamTable, events: list[Event], time_scale: float = 1.0) -> None:
        self.params = params
        self._events = events  # the commander's outbox (shared)
        self.time_scale = time_scale
        self.gcs_t_us: int | None = None  # last GCS heartbeat
        self.gcs_lost = False
        self.offboard_t_us: int | None = None  # last offboard setpoint
        self.fence_breached = False
        self.battery_warned = False
        self.position_lost = False  # in flight without a valid position estimate

    def _say(self, severity: Severity, text: str) -> None:
        self._events.append(StatusText(severity, text))

    def on_arm(self) -> None:
        self.gcs_lost = False
        self.fence_breached = False

    def _wall_timeout_us(self, seconds: float) -> float:
        return seconds * 1e6 * max(self.time_scale, 1e-3)

    # ---------------------------------------------------------------- links
    def on_gcs_heartbeat(self, t_us: int) -> None:
        self.gcs_t_us = t_us
        if self.gcs_lost:
            self.gcs_lost = False
            self._say(Severity.INFO, "Data link regained")

    def link_loss(self, t_us: int, *, flying: bool) -> Reaction | None:
        if self.gcs_t_us is None or self.gcs_lost or not flying:
            return None
        if t_us - self.gcs_t_us > self._wall_timeout_us(self.params.get("COM_DL_LOSS_T")):
            self.gcs_lost = True
            act = self.params.get_int("NAV_DLL_ACT")
            self._say(Severity.CRITICAL, "Data link lost" + ("" if act else " (no action: NAV_DLL_ACT 0)"))
            return Reaction(act, "data link lost")
        return None

    def offboard_fresh(self, t_us: int) -> bool:
        return self.offboard_t_us is not None and t_us - self.offboard_t_us <= self._wall_timeout_us(self.params.get("COM_OF_LOSS_T"))

    # ---------------------------------------------------------------- the vehicle
    def geofence(self, est: StateEstimate) -> Reaction | None:
        p = self.params
        x, y, z = est.pos_ned_m
        r_max, h_max = p.get("GF_MAX_HOR_DIST"), p.get("GF_MAX_VER_DIST")
        out = (r_max > 0 and math.hypot(x, y) > r_max) or (h_max > 0 and -z > h_max)
        if out and not self.fence_breached:
            self.fence_breached = True
            act = p.get_int("GF_ACTION")
            self._say(Severity.CRITICAL, "Geofence breached")
            if act >= 2:
                return Reaction({2: 1, 3: 2}[act], "geofence")
        elif not out:
            self.fence_breached = False
        return None

    def battery(self, soc: float) -> None:
        if not self.battery_warned and soc <= self.params.get("BAT_LOW_THR"):
            self.battery_warned = True
            self._say(Severity.WARNING, f"Battery low: {soc * 100:.0f} %")

    def position(self, est: StateEstimate, *, flying: bool, landing: bool) -> Reaction | None:
        """``landing``: already in the Land descent (nothing more to do)."""
        if est.position_valid:
            if self.position_lost:
                self.position_lost = False
                self._say(Severity.INFO, "Position estimate regained")
            return None
        if self.position_lost or not flying:
            return None
        self.position_lost = True
        self._say(Severity.CRITICAL, "Position estimate lost (no fix): descending")
        return None if landing else Reaction(3, "position lost")
