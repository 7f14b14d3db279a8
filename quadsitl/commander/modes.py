"""The mode and arming state machine: armed, flying, the flight mode, and what each needs.

A plain object owning the vehicle's arming state (armed; ``flying``: rotors commanded;
the touchdown time that starts the auto-disarm) and the mode. It answers the questions a
request asks before anything changes — may the vehicle arm (``prearm_reason``,
``arm_refusal``), may a mode be entered (``mode_refusal``: the mode's needs from
``state.TRANSITIONS`` against what holds now, ``satisfied``) — and detects the touchdown that
ends a landing. The mode itself changes in one place, ``Commander._enter``, which activates
the mode's task with the previous task's last setpoint.
"""

from __future__ import annotations

import math

from firmware_sim.bus import SensorId, SensorStatus
from quadsitl.commander.state import ARMABLE_MODES, LandedState, Mode, Need, Result, check_transition
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.params import ParamTable


class ModeMachine:
    def __init__(self, params: ParamTable) -> None:
        self.params = params
        self.mode = Mode.HOLD
        self.armed = False
        self.flying = False  # rotors commanded (Setpoint.armed)
        self.landed_t_us: int | None = None  # touchdown: auto-disarm after COM_DISARM_LAND

    # ---------------------------------------------------------------- arming
    def prearm_reason(self, est: StateEstimate | None, sensors: SensorStatus | None, battery_soc: float) -> str | None:
        """None when arming is allowed, else why not (also SYS_STATUS PREARM_CHECK)."""
        p = self.params
        if est is None:
            return "no state estimate yet"
        if not est.attitude_valid:
            return "attitude estimate not valid"
        if not est.position_valid and not p.get_int("COM_ARM_WO_GPS"):
            return "no valid position estimate"
        st = sensors
        if st is not None:
            for sensor in (SensorId.IMU, SensorId.MAG, SensorId.BARO, SensorId.POSITION):
                if sensor in st.present and sensor not in st.healthy:
                    if sensor is SensorId.POSITION and p.get_int("COM_ARM_WO_GPS"):
                        continue
                    return f"{sensor.value} sensor unhealthy"
            if SensorId.IMU not in st.present:
                return "no IMU"
        if battery_soc <= p.get("BAT_LOW_THR"):
            return f"battery low ({battery_soc * 100:.0f} %)"
        return None

    def arm_refusal(self, *, on_ground: bool, prearm: str | None, has_mission: bool) -> tuple[str, Result] | None:
        if not on_ground:
            return "Arming denied: not landed", Result.DENIED
        if self.mode not in ARMABLE_MODES:
            return f"Arming denied: not in {self.mode.value} mode", Result.DENIED
        if prearm:
            return f"Preflight Fail: {prearm}", Result.DENIED
        if self.mode is Mode.MISSION and not has_mission:
            return "Preflight Fail: no mission", Result.DENIED
        return None

    def landed_state(self, *, on_ground: bool, taking_off: bool, landing: bool) -> LandedState:
        """EXTENDED_SYS_STATE's landed state (``taking_off``, ``landing``: the sequencer's move)."""
        if not self.flying and on_ground:
            return LandedState.ON_GROUND
        if taking_off:
            return LandedState.TAKEOFF
        return LandedState.LANDING if landing else LandedState.IN_AIR

    def set_armed(self, armed: bool) -> None:
        self.armed = armed
        self.flying = False
        self.landed_t_us = None

    def start_flying(self) -> bool:
        """Rotors on; True if they were off (the caller starts the reference at the ground)."""
        if self.flying:
            return False
        self.flying = True
        self.landed_t_us = None
        return True

    # ---------------------------------------------------------------- modes
    def mode_refusal(self, mode: Mode, satisfied: frozenset[Need], *, position_lost: bool) -> tuple[str, Result] | None:
        """Why ``mode`` may not be entered now (None: it may)."""
        reason = check_transition(mode, satisfied)
        if reason:
            return f"Mode change denied: {reason}", Result.DENIED
        if position_lost and self.flying and mode is not Mode.LAND:
            # holding needs a position too: the position-loss descent goes on (failsafe.py)
            return f"Mode change denied: {mode.value}: needs {Need.POSITION.value}", Result.DENIED
        if mode is Mode.RTL and not self.flying:
            return "RTL denied: not flying", Result.TEMPORARILY_REJECTED
        if mode is Mode.LAND and not self.flying and not self.armed:
            return "Land denied: landed", Result.TEMPORARILY_REJECTED
        return None

    # ---------------------------------------------------------------- landing
    @staticmethod
    def touched_down(est: StateEstimate, on_ground: bool) -> bool:
        v = est.vel_ned_m_s
        # without a fix the horizontal velocity is dead-reckoned: only the vertical one counts
        slow = abs(v[2]) < 0.5 and (not est.position_valid or math.hypot(v[0], v[1]) < 0.5)
        return on_ground and slow

    def landed(self, t_us: int) -> None:
        self.flying = False
        self.landed_t_us = t_us

    def disarm_due(self, t_us: int) -> bool:
        """Landed for COM_DISARM_LAND (negative: never)."""
        if self.flying or self.landed_t_us is None:
            return False
        delay = self.params.get("COM_DISARM_LAND")
        return delay >= 0 and (t_us - self.landed_t_us) * 1e-6 >= delay
