"""Commander monitors: landing detection and auto-disarm, GCS and offboard link loss, geofence,
battery, position loss — all on simulated time; link timers scaled by ``time_scale`` (see
commander.py).

Position loss (the estimate's ``position_valid`` false: no fix for the estimator's timeout, no
other source), as PX4's failsafe without RC: every mode but Land needs a position, so the
vehicle leaves it for a descent straight down at ``MPC_LAND_SPEED`` (PX4's Descend, which a
ground station sees as AUTO.LAND), with a CRITICAL STATUSTEXT. That descent is flown by the
baseline PID, whose horizontal loops hold the vehicle level without a fix (GPI and TFL need
position feedback); modes that need a position are refused until it is back.

A mixin of ``Commander`` (kept apart so each file stays readable).
"""

from __future__ import annotations

import math

from quadsitl.commander.state import MissionState, Mode, Severity
from quadsitl.commander.steps import Land, Step
from quadsitl.estimation.estimate import StateEstimate


class FailsafeMixin:
    # the Commander's attributes this mixin sets (see commander.py)
    _landed_t_us: int | None
    _step: Step | None

    def _check_landing(self, t_us: int, est: StateEstimate, on_ground: bool) -> None:
        if not self.armed:
            return
        v = est.vel_ned_m_s
        # without a fix the horizontal velocity is dead-reckoned: only the vertical one counts
        slow = abs(v[2]) < 0.5 and (not est.position_valid or math.hypot(v[0], v[1]) < 0.5)
        if self.flying and isinstance(self._step, Land) and on_ground and slow:
            self.flying = False
            self._landed_t_us = t_us
            mission = self.mode is Mode.MISSION
            self.say(Severity.INFO, "Landing detected: mission finished" if mission else "Landing detected")
            self._step = None
            self._steps.clear()
            self._hold_here(t_us)
            if mission:
                self.mission_state = MissionState.COMPLETE
        if not self.flying and self._landed_t_us is not None:
            delay = self.params.get("COM_DISARM_LAND")
            if delay >= 0 and (t_us - self._landed_t_us) * 1e-6 >= delay:
                self.disarm(t_us, reason="landed")
                self._landed_t_us = None
                if self.mode is not Mode.MISSION:
                    self.mode = Mode.HOLD

    def _wall_timeout_us(self, seconds: float) -> float:
        return seconds * 1e6 * max(self.time_scale, 1e-3)

    def _check_link_loss(self, t_us: int) -> None:
        if self._gcs_t_us is None or self._gcs_lost or not self.flying:
            return
        if t_us - self._gcs_t_us > self._wall_timeout_us(self.params.get("COM_DL_LOSS_T")):
            self._gcs_lost = True
            act = self.params.get_int("NAV_DLL_ACT")
            self.say(Severity.CRITICAL, "Data link lost" + ("" if act else " (no action: NAV_DLL_ACT 0)"))
            self._failsafe(act, t_us, "data link lost")

    def _offboard_fresh(self, t_us: int) -> bool:
        return self._offboard_t_us is not None and t_us - self._offboard_t_us <= self._wall_timeout_us(self.params.get("COM_OF_LOSS_T"))

    def _check_offboard_loss(self, t_us: int) -> None:
        if self.mode is Mode.OFFBOARD and not self._offboard_fresh(t_us):
            self.say(Severity.CRITICAL, "Offboard setpoints lost: holding")
            self._enter(Mode.HOLD, t_us)

    def _check_geofence(self, t_us: int, est: StateEstimate) -> None:
        p = self.params
        x, y, z = est.pos_ned_m
        r_max, h_max = p.get("GF_MAX_HOR_DIST"), p.get("GF_MAX_VER_DIST")
        out = (r_max > 0 and math.hypot(x, y) > r_max) or (h_max > 0 and -z > h_max)
        if out and not self._fence_breached:
            self._fence_breached = True
            act = p.get_int("GF_ACTION")
            self.say(Severity.CRITICAL, "Geofence breached")
            if act >= 2:
                self._failsafe({2: 1, 3: 2}[act], t_us, "geofence")
        elif not out:
            self._fence_breached = False

    def _check_battery(self) -> None:
        if not self._battery_warned and self.battery.soc <= self.params.get("BAT_LOW_THR"):
            self._battery_warned = True
            self.say(Severity.WARNING, f"Battery low: {self.battery.soc * 100:.0f} %")

    def _check_position_loss(self, t_us: int, est: StateEstimate) -> None:
        if est.position_valid:
            if self.position_lost:
                self.position_lost = False
                self.say(Severity.INFO, "Position estimate regained")
            return
        if self.position_lost or not self.flying:
            return
        self.position_lost = True
        self.say(Severity.CRITICAL, "Position estimate lost (no fix): descending")
        if not (self.mode is Mode.LAND and isinstance(self._step, Land)):
            self._failsafe(3, t_us, "position lost")

    def _failsafe(self, action: int, t_us: int, why: str) -> None:
        """action: 0 none, 1 hold, 2 return, 3 land."""
        if action == 0 or not self.flying:
            return
        target = {1: Mode.HOLD, 2: Mode.RTL, 3: Mode.LAND}[action]
        if self.position_lost and target is not Mode.LAND:
            # hold and return need a position: the position-loss descent goes on
            self.say(Severity.WARNING, f"Failsafe ({why}): {target.value} needs a position, descending")
            return
        self.say(Severity.WARNING, f"Failsafe ({why}): {target.value}")
        self._enter(target, t_us)
