"""The commander: arming, flight modes, failsafes and mission execution — the SetpointSource.

Pure and synchronous. The daemon calls ``update(t_us, est, on_ground, sensors, thrust)`` a few
tens of times per simulated second (timers, failsafes, step sequencing, landing detection) and
the embedded runtime calls ``setpoint(t_us, est)`` at the control rate (it only samples the
current smooth reference). The MAVLink link calls the request methods (``arm``, ``set_mode``,
``takeoff``, ...) which answer with a ``Reply``; what the vehicle has to say (STATUSTEXT,
MISSION_ITEM_REACHED) is queued as events, drained by the link.

Positions are NED metres relative to home (flat ground at z = 0). Every move is planned from
the end of the current reference as a queue of steps (go-to, wait, descend, item reached),
each turned into a smooth ``motion`` trajectory when it starts, so requests can re-plan at any
time. Mission items (``mission.mavlink_items.MissionItem``, PX4 semantics: seq 0 is flown)
become steps one item at a time.

Link-loss timers run on simulated time, scaled: ``time_scale`` is simulated seconds per wall
second (the ``--speed`` factor, or the measured one at ``--speed max``), because the peers'
heartbeats come at wall-clock rates. A 10 s ``COM_DL_LOSS_T`` at ``--speed 10`` is thus
100 s of simulated time, i.e. 10 s of the operator's time, as with a real vehicle.
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from firmware_sim.bus import SensorId, SensorStatus
from mission.flat_reference import FlatReference, Trajectory, Vec3
from mission.geo import GeoPoint
from mission.mavlink_items import Cmd, MissionItem
from quadsitl.commander.battery import Battery
from quadsitl.commander.failsafe import FailsafeMixin
from quadsitl.commander.items import ItemsMixin
from quadsitl.commander.motion import Hold, Limits
from quadsitl.commander.offboard import OffboardFilter, OffboardTarget
from quadsitl.commander.state import (
    ARMABLE_MODES,
    OK,
    Event,
    LandedState,
    MissionState,
    Mode,
    Need,
    Reply,
    Result,
    Severity,
    StatusText,
    check_transition,
)
from quadsitl.commander.steps import Goto, Land, SequencerMixin, StartPlan, Step, Stop, Then
from quadsitl.control.base import Setpoint
from quadsitl.control.model import VehicleModel
from quadsitl.control.registry import RefKind, controller_for
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.params import ParamTable


class _Frozen:
    """The reference at one instant, kept while the next move is planned (Stop brakes from it)."""

    duration_s = 0.0

    def __init__(self, ref: FlatReference) -> None:
        self._ref = ref

    def sample(self, t_s: float) -> FlatReference:
        return self._ref


class Commander(SequencerMixin, ItemsMixin, FailsafeMixin):
    def __init__(
        self,
        params: ParamTable,
        home: GeoPoint,
        *,
        time_scale: float = 1.0,
        model: VehicleModel | None = None,
    ) -> None:
        # With a vehicle model, missions are planned by guidance.plan_mission (splines, TFL
        # paths, feasibility); without one, item by item with the commander's own moves.
        self.model = model
        self._mplan = None  # guidance.mission.MissionPlan being flown
        self._mplan_t0_us = 0
        self._mplan_off = 0
        self._mplan_last_s = -1.0
        self._final_pending = False
        self._mplan_prev_us: int | None = None
        self._gate_held_s = 0.0
        self.params = params
        self.home = home
        self.time_scale = time_scale
        self.armed = False
        self.mode = Mode.HOLD
        self.flying = False  # rotors commanded (Setpoint.armed)
        self.on_ground = True
        self.mission: tuple[MissionItem, ...] = ()
        self.mission_seq = 0
        self.mission_state = MissionState.NO_MISSION
        self.speed_override_m_s: float | None = None
        self.controller_override: str | None = None
        self.est: StateEstimate | None = None
        self.sensors: SensorStatus | None = None
        self.battery = Battery(
            params.get("BAT1_CAPACITY"), params.get_int("BAT1_N_CELLS"),
            params.get("BAT1_R_INTERNAL"), params.get("QS_HOVER_POWER"),
        )
        self._events: list[Event] = []
        self._steps: list[Step] = []
        self._step: Step | None = None
        self._step_t0_us = 0
        self._traj: Trajectory = Hold((0.0, 0.0, 0.0), 0.0)
        self._traj_t0_us = 0
        self._offboard: OffboardFilter | None = None
        self._offboard_target: OffboardTarget | None = None
        self._offboard_t_us: int | None = None
        self._gcs_t_us: int | None = None
        self._gcs_lost = False
        self._fence_breached = False
        self._landed_t_us: int | None = None
        self._battery_warned = False
        self.position_lost = False  # in flight without a valid position estimate (failsafe.py)
        self._takeoff_alt_m: float | None = None  # of the last NAV_TAKEOFF (None: MIS_TAKEOFF_ALT)
        self._t_us = 0
        self._last_setpoint: Setpoint | None = None

    # ================================================================ runtime side
    def setpoint(self, t_us: int, est: StateEstimate) -> Setpoint:
        """SetpointSource: the reference to fly now (cheap: samples the current trajectory)."""
        if self._mplan is not None:
            ctrl, ref = self._mplan.setpoint((t_us - self._mplan_t0_us) * 1e-6, mission_start_s=self._mplan_t0_us * 1e-6)
            return Setpoint(controller=ctrl, ref=ref, armed=self.armed and self.flying)
        if self.mode is Mode.OFFBOARD and self._offboard is not None:
            ref = self._offboard.step(t_us)
        else:
            ref = self._traj.sample((t_us - self._traj_t0_us) * 1e-6)
        ctrl, armed = self.controller_name(), self.armed and self.flying
        last = self._last_setpoint
        if last is not None and last.ref is ref and last.controller == ctrl and last.armed == armed:
            return last  # a hold or a finished move: the same reference object every tick
        self._last_setpoint = last = Setpoint(controller=ctrl, ref=ref, armed=armed)
        return last

    def controller_name(self) -> str:
        """The controller of the commander's own moves (trajectories), from the choice in
        force: a USER_4 item of an unplanned mission, else QS_CTRL; QS_CTRL_GND near the ground."""
        choice = self.controller_override or self.params.controller_choice()
        step = self._step
        if (isinstance(step, Goto) and step.takeoff) or isinstance(step, Land):
            choice = self.params.controller_choice("QS_CTRL_GND")
        if self.position_lost:
            return "pid"  # the descent without a fix: PID holds level on the baro (failsafe.py)
        ctrl = controller_for(choice, RefKind.TRAJECTORY)
        assert ctrl is not None  # every choice flies trajectories (control.registry)
        return ctrl

    def reference(self, t_us: int) -> FlatReference:
        if self._mplan is not None:
            _, ref = self._mplan.setpoint((t_us - self._mplan_t0_us) * 1e-6, mission_start_s=self._mplan_t0_us * 1e-6)
            if isinstance(ref, FlatReference):
                return ref
            est = self.est
            pos = est.pos_ned_m if est is not None else (0.0, 0.0, 0.0)
            return FlatReference(pos_ned_m=pos, yaw_rad=est.yaw_rad if est is not None else 0.0)
        if self.mode is Mode.OFFBOARD and self._offboard is not None:
            return self._offboard.step(t_us)
        return self._traj.sample((t_us - self._traj_t0_us) * 1e-6)

    def update(
        self,
        t_us: int,
        est: StateEstimate,
        on_ground: bool,
        sensors: SensorStatus | None,
        thrust_n: float,
    ) -> None:
        """Timers, failsafes, landing detection and step sequencing (a few tens of Hz)."""
        dt = max(0.0, (t_us - self._t_us) * 1e-6)
        self._t_us = t_us
        self.est = est
        self.sensors = sensors
        self.on_ground = on_ground
        bat, p = self.battery, self.params
        bat.capacity_mah, bat.n_cells = p.get("BAT1_CAPACITY"), p.get_int("BAT1_N_CELLS")
        bat.r_ohm, bat.w_per_kg = p.get("BAT1_R_INTERNAL"), p.get("QS_HOVER_POWER")
        bat.step(dt, thrust_n, self.armed)
        self._check_landing(t_us, est, on_ground)
        if self.armed:
            self._check_link_loss(t_us)
            self._check_offboard_loss(t_us)
            self._check_geofence(t_us, est)
            self._check_battery()
        self._check_position_loss(t_us, est)
        self._sequence(t_us, est)

    def fault(self, t_us: int, reason: str) -> None:
        """An internal error in guidance: drop every plan and hold where the vehicle is."""
        self._mplan = None
        self._offboard = None
        self._steps.clear()
        self._step = None
        est = self.est
        if est is not None:
            z = min(est.pos_ned_m[2], 0.0)
            self._set_traj(Hold((est.pos_ned_m[0], est.pos_ned_m[1], z), est.yaw_rad), t_us)
        self.mode = Mode.HOLD
        if self.mission_state is MissionState.ACTIVE:
            self.mission_state = MissionState.PAUSED
        self.say(Severity.CRITICAL, f"Guidance fault, holding: {reason}"[:200])

    def drain_events(self) -> list[Event]:
        ev, self._events = self._events, []
        return ev

    def say(self, severity: Severity, text: str) -> None:
        self._events.append(StatusText(severity, text))

    # ================================================================ derived state
    @property
    def landed_state(self) -> LandedState:
        if not self.flying and self.on_ground:
            return LandedState.ON_GROUND
        if isinstance(self._step, Goto) and self._step.takeoff:
            return LandedState.TAKEOFF
        if isinstance(self._step, Land):
            return LandedState.LANDING
        return LandedState.ON_GROUND if self.on_ground and not self.flying else LandedState.IN_AIR

    def _satisfied(self) -> frozenset[Need]:
        s = {Need.HOME}
        if self.mission:
            s.add(Need.MISSION)
        if self.est is None or self.est.position_valid:
            s.add(Need.POSITION)
        if self.flying:
            s.add(Need.AIRBORNE)
        if self._offboard_fresh(self._t_us):
            s.add(Need.OFFBOARD_STREAM)
        return frozenset(s)

    def prearm_reason(self) -> str | None:
        """None when arming is allowed, else why not (also SYS_STATUS PREARM_CHECK)."""
        est = self.est
        if est is None:
            return "no state estimate yet"
        if not est.attitude_valid:
            return "attitude estimate not valid"
        if not est.position_valid and not self.params.get_int("COM_ARM_WO_GPS"):
            return "no valid position estimate"
        st = self.sensors
        if st is not None:
            for sensor in (SensorId.IMU, SensorId.MAG, SensorId.BARO, SensorId.POSITION):
                if sensor in st.present and sensor not in st.healthy:
                    if sensor is SensorId.POSITION and self.params.get_int("COM_ARM_WO_GPS"):
                        continue
                    return f"{sensor.value} sensor unhealthy"
            if SensorId.IMU not in st.present:
                return "no IMU"
        if self.battery.soc <= self.params.get("BAT_LOW_THR"):
            return f"battery low ({self.battery.soc * 100:.0f} %)"
        return None

    # ================================================================ requests (from the link)
    def arm(self, t_us: int, *, force: bool = False) -> Reply:
        if self.armed:
            return OK
        if not force:
            if not self.on_ground:
                return self._deny("Arming denied: not landed")
            if self.mode not in ARMABLE_MODES:
                return self._deny(f"Arming denied: not in {self.mode.value} mode")
            reason = self.prearm_reason()
            if reason:
                return self._deny(f"Preflight Fail: {reason}", Result.DENIED)
            if self.mode is Mode.MISSION and not self.mission:
                return self._deny("Preflight Fail: no mission")
        self.armed = True
        self.flying = False
        self._landed_t_us = None
        self._gcs_lost = False
        self._fence_breached = False
        self.say(Severity.INFO, "Armed")
        self._enter(self.mode, t_us)  # Takeoff/Mission/Offboard start flying on arm
        return OK

    def disarm(self, t_us: int, *, force: bool = False, reason: str = "") -> Reply:
        if not self.armed:
            return OK
        if self.flying and not self.on_ground and not force:
            return self._deny("Disarming denied: not landed")
        self.armed = False
        self.flying = False
        self._mplan = None
        self._steps.clear()
        self._step = None
        self._hold_here(t_us)
        self.say(Severity.INFO, f"Disarmed{(' (' + reason + ')') if reason else ''}")
        return OK

    def set_mode(self, mode: Mode, t_us: int) -> Reply:
        if mode is self.mode and mode not in (Mode.TAKEOFF, Mode.LAND, Mode.RTL, Mode.HOLD):
            return OK
        reason = check_transition(mode, self._satisfied())
        if reason:
            return self._deny(f"Mode change denied: {reason}")
        if self.position_lost and self.flying and mode is not Mode.LAND:
            # holding needs a position too: the position-loss descent goes on (failsafe.py)
            return self._deny(f"Mode change denied: {mode.value}: needs {Need.POSITION.value}")
        if mode is Mode.RTL and not self.flying:
            return self._deny("RTL denied: not flying", Result.TEMPORARILY_REJECTED)
        if mode is Mode.LAND and not self.flying and not self.armed:
            return self._deny("Land denied: landed", Result.TEMPORARILY_REJECTED)
        self._enter(mode, t_us)
        return OK

    def takeoff(self, t_us: int, alt_above_home_m: float | None = None) -> Reply:
        if alt_above_home_m is not None:
            if not 0.5 <= alt_above_home_m <= 500.0:
                return self._deny(f"Takeoff denied: altitude {alt_above_home_m:.1f} m above home out of range")
            self._takeoff_alt_m = alt_above_home_m
        else:
            self._takeoff_alt_m = None  # MIS_TAKEOFF_ALT when the climb starts
        # in the air, Takeoff climbs (or descends) to the altitude, as PX4's Takeoff mode does
        reason = check_transition(Mode.TAKEOFF, self._satisfied())
        if reason:
            return self._deny(f"Takeoff denied: {reason}")
        self._enter(Mode.TAKEOFF, t_us)
        return OK

    def land(self, t_us: int) -> Reply:
        if not self.armed:
            return self._deny("Land denied: disarmed", Result.TEMPORARILY_REJECTED)
        self._enter(Mode.LAND, t_us)
        if not self.flying:
            self._landed_t_us = t_us  # already on the ground: disarm after COM_DISARM_LAND
        return OK

    def start_mission(self, t_us: int, first: int | None = None) -> Reply:
        if not self.mission:
            return self._deny("Mission start denied: no mission")
        if first is not None and 0 <= first < len(self.mission):
            self.mission_seq = first
        if self.mission_state is MissionState.COMPLETE:
            self.mission_seq = 0 if first is None else self.mission_seq
        return self.set_mode(Mode.MISSION, t_us) if self.mode is not Mode.MISSION else self._restart_mission(t_us)

    def _restart_mission(self, t_us: int) -> Reply:
        self._enter(Mode.MISSION, t_us)
        return OK

    def set_mission(self, items: Sequence[MissionItem], t_us: int) -> None:
        """A new mission was accepted by the mission server (the old one is replaced)."""
        self.mission = tuple(items)
        self.mission_seq = 0
        self.speed_override_m_s = None
        self.controller_override = None
        self.mission_state = MissionState.NOT_STARTED if items else MissionState.NO_MISSION
        if self.mode is Mode.MISSION:
            self._enter(Mode.HOLD, t_us)
            self.say(Severity.WARNING, "Mission changed: holding")

    def set_mission_current(self, seq: int, t_us: int) -> Reply:
        if not 0 <= seq < len(self.mission):
            return self._deny(f"Mission item {seq} does not exist ({len(self.mission)} items)")
        self.mission_seq = seq
        if self.mode is Mode.MISSION and self.armed:
            self._enter(Mode.MISSION, t_us)
        elif self.mission_state is MissionState.COMPLETE:
            self.mission_state = MissionState.PAUSED
        return OK

    def reposition(self, t_us: int, pos_ned_m: Vec3 | None, yaw_rad: float | None, speed_m_s: float | None) -> Reply:
        if not self.flying:
            return self._deny("Reposition denied: not flying", Result.TEMPORARILY_REJECTED)
        if self.position_lost:
            return self._deny(f"Reposition denied: needs {Need.POSITION.value}")
        self._enter(Mode.HOLD, t_us)
        if pos_ned_m is not None or yaw_rad is not None:
            end = self._ref_end()
            target = pos_ned_m if pos_ned_m is not None else end[0]
            self._plan(t_us, [Goto(target, yaw_rad, speed_m_s, self.params.get("NAV_ACC_RAD"))])
        return OK

    def change_speed(self, speed_m_s: float) -> Reply:
        if not 0.0 < speed_m_s <= 50.0:
            return self._deny(f"Speed {speed_m_s:g} m/s out of range")
        self.speed_override_m_s = speed_m_s
        return OK

    def on_gcs_heartbeat(self, t_us: int) -> None:
        self._gcs_t_us = t_us
        if self._gcs_lost:
            self._gcs_lost = False
            self.say(Severity.INFO, "Data link regained")

    def on_offboard_target(self, t_us: int, target: OffboardTarget) -> None:
        self._offboard_target = target
        self._offboard_t_us = t_us
        if self._offboard is not None:
            self._offboard.target = target

    # ================================================================ internals
    def _deny(self, text: str, result: Result = Result.DENIED) -> Reply:
        self.say(Severity.CRITICAL, text)
        return Reply(result, text)

    def _limits(self, speed_h: float | None = None, climb: float | None = None) -> Limits:
        p = self.params
        cruise = speed_h or self.speed_override_m_s or p.get("MPC_XY_CRUISE")
        return Limits(
            speed_h_m_s=cruise,
            speed_up_m_s=climb or p.get("MPC_Z_VEL_MAX_UP"),
            speed_down_m_s=p.get("MPC_Z_VEL_MAX_DN"),
            acc_h_m_s2=p.get("MPC_ACC_HOR"),
            acc_v_m_s2=p.get("MPC_ACC_VERT"),
            yaw_rate_rad_s=math.radians(p.get("MPC_YAWRAUTO_MAX")),
        )

    def _ref_end(self) -> tuple[Vec3, float]:
        """Where the current reference is now (new moves start here)."""
        ref = self.reference(self._t_us)
        return ref.pos_ned_m, ref.yaw_rad

    def _set_traj(self, traj: Trajectory, t_us: int) -> None:
        self._traj = traj
        self._traj_t0_us = t_us

    def _hold_here(self, t_us: int) -> None:
        if self.flying:
            pos, yaw = self._ref_end()
        elif self.est is not None:
            pos, yaw = self.est.pos_ned_m, self.est.yaw_rad
        else:
            pos, yaw = (0.0, 0.0, 0.0), 0.0
        self._set_traj(Hold(pos, yaw), t_us)

    def _plan(self, t_us: int, steps: list[Step]) -> None:
        self._steps = list(steps)
        self._step = None
        self._start_next(t_us)

    def _enter(self, mode: Mode, t_us: int) -> None:
        previous = self.mode
        ref = self.reference(self._t_us)
        moving = self.flying and math.hypot(*ref.vel_ned_m_s) > 0.3
        if self._mplan is not None or (self.mode is Mode.OFFBOARD and self._offboard is not None):
            # leave the planned mission / the offboard reference where it is now: every new
            # move starts there (no jump back to an older reference), braking if it moves
            self._mplan = None
            self._offboard = None
            self._set_traj(_Frozen(ref), t_us)
        self.mode = mode
        if previous is Mode.MISSION and mode is not Mode.MISSION and self.mission_state is MissionState.ACTIVE:
            self.mission_state = MissionState.PAUSED
        if previous is not mode:
            self.say(Severity.INFO, f"Mode {mode.value}")
        self._steps.clear()
        self._step = None
        if mode is not Mode.OFFBOARD:
            self._offboard = None
        if not self.armed:
            self._hold_here(t_us)
            return
        # a moving reference first brakes to rest; what follows is planned from there
        brake: list[Step] = [Stop()] if moving else []
        if mode in (Mode.HOLD, Mode.POSITION):
            if moving:
                self._plan(t_us, brake)
            else:
                self._hold_here(t_us)
        elif mode is Mode.TAKEOFF:
            alt = self._takeoff_alt_m or self.params.get("MIS_TAKEOFF_ALT")
            self._start_flying(t_us)

            def climb() -> list[Step]:
                (x, y, _), _yaw = self._ref_end()
                return [Goto((x, y, -alt), None, None, 0.5, takeoff=True)]

            self._plan(t_us, brake + [Then(climb)])
        elif mode is Mode.LAND:
            if not self.flying:
                self._hold_here(t_us)
                return
            self._plan(t_us, brake + [Then(self._land_steps)])
        elif mode is Mode.RTL:
            self._plan(t_us, brake + [Then(self._rtl_steps)])
        elif mode is Mode.MISSION:
            self.mission_state = MissionState.ACTIVE
            steps: list[Step] = list(brake)
            if not self.flying:
                self._start_flying(t_us)
                first = self.mission[self.mission_seq] if self.mission else None
                (x, y, _), _ = self._ref_end()
                if first is not None and first.command == Cmd.NAV_TAKEOFF and self.model is not None:
                    # the ground phase is flown by QS_CTRL_GND; the plan starts in the air
                    z = self._item_ned(first)[2]
                    steps.append(Goto((x, y, min(z, -0.5)), None, None, 0.5, takeoff=True))
                elif first is None or first.command != Cmd.NAV_TAKEOFF:
                    # PX4: a mission started on the ground climbs to MIS_TAKEOFF_ALT first
                    steps.append(Goto((x, y, -self.params.get("MIS_TAKEOFF_ALT")), None, None, 0.5, takeoff=True))
            if self.model is not None:
                steps.append(StartPlan())
            self._plan(t_us, steps)
        elif mode is Mode.OFFBOARD:
            pos, yaw = self._ref_end() if self.flying else (self.est.pos_ned_m if self.est else (0.0, 0.0, 0.0), self.est.yaw_rad if self.est else 0.0)
            p = self.params
            f = OffboardFilter(pos, yaw, p.get("MPC_OFF_TAU"), max(p.get("MPC_XY_CRUISE"), 1.0) * 2.0, p.get("MPC_ACC_HOR") * 2.0)
            if self._offboard_target is not None:
                f.target = self._offboard_target
            f.step(t_us)
            self._offboard = f
            self._start_flying(t_us)

    def _start_flying(self, t_us: int) -> None:
        if not self.flying:
            self.flying = True
            self._landed_t_us = None
            est = self.est
            pos = est.pos_ned_m if est is not None else (0.0, 0.0, 0.0)
            yaw = est.yaw_rad if est is not None else 0.0
            # start from the ground under the vehicle: the reference must not pull it down
            self._set_traj(Hold((pos[0], pos[1], min(pos[2], 0.0)), yaw), t_us)

    # ---------------------------------------------------------------- monitors
