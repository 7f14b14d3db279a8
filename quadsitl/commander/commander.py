"""The commander: arming, flight modes, failsafes and mission execution — the SetpointSource.

Pure and synchronous. The daemon calls ``update(t_us, est, on_ground, sensors, thrust)`` a few
tens of times per simulated second (timers, failsafes, step sequencing, landing detection) and
the embedded runtime calls ``setpoint(t_us, est)`` at the control rate (it only samples the
current smooth reference). The MAVLink link calls the request methods (``arm``, ``set_mode``,
``takeoff``, ...) which answer with a ``Reply``; what the vehicle has to say (STATUSTEXT,
MISSION_ITEM_REACHED) is queued as events, drained by the link.

A thin composition of four parts, each a plain object owning its state:

- ``modes.ModeMachine``: armed, flying, the mode; arming checks, what a mode needs, touchdown;
- ``sequencer.Sequencer``: the commander's own moves (take-off, go-to, brake, land, RTL);
- ``failsafe.FailsafeMonitor``: link loss, offboard loss, geofence, battery, position loss;
- ``mission_runner.MissionRunner``: the uploaded mission and the planned mission being flown.

A mode changes in one place, ``_enter``: as PX4's flight mode manager does with its flight
tasks, the new mode's task is activated with the previous task's last setpoint (a moving
reference first brakes from where it is, so the hand-over is bumpless), and only after
``ModeMachine.mode_refusal`` checked the mode's needs (``state.TRANSITIONS``).

Positions are NED metres relative to home (flat ground at z = 0). Mission items (PX4: seq 0
is flown) are planned by ``guidance.mission.plan_mission``, at upload or start (plan_handoff.py).
"""

from __future__ import annotations

import math
from collections.abc import Sequence

from firmware_sim.bus import SensorStatus
from mission.flat_reference import FlatReference, Vec3
from mission.geo import GeoPoint
from mission.mavlink_items import Cmd, MissionItem
from quadsitl.commander.battery import Battery
from quadsitl.commander.failsafe import FailsafeMonitor, Reaction
from quadsitl.commander.mission_runner import MissionRunner, Outcome
from quadsitl.commander.modes import ModeMachine
from quadsitl.commander.offboard import OffboardFilter, OffboardTarget
from quadsitl.commander.plan_handoff import PlanHandoff, estimated_pose, ground_start, plan_request
from quadsitl.commander.sequencer import Goto, Land, Progress, Sequencer, StartPlan, Step, Stop, Then, climb_steps, land_steps, rtl_steps
from quadsitl.commander.state import OK, Event, LandedState, MissionState, Mode, Need, Reply, Result, Severity, StatusText, check_transition
from quadsitl.control.base import Setpoint, setpoint_of
from quadsitl.control.model import VehicleModel
from quadsitl.control.registry import RefKind, controller_for
from quadsitl.estimation.estimate import StateEstimate
from quadsitl.guidance.mission import item_ned
from quadsitl.guidance.preplan import Planned, PlanRequest
from quadsitl.params import ParamTable


class Commander:
    def __init__(self, params: ParamTable, home: GeoPoint, *, model: VehicleModel, time_scale: float = 1.0) -> None:
        self.params = params
        self.home = home
        self.model = model  # the planner's feasibility limits
        self._events: list[Event] = []
        self.modes = ModeMachine(params)
        self.moves = Sequencer(params)
        self.failsafe = FailsafeMonitor(params, self._events, time_scale)
        self.runner = MissionRunner(params, self._events)
        self.handoff = PlanHandoff()  # the plan made off the loop (plan_handoff.py)
        self.on_ground = True
        self.est: StateEstimate | None = None
        self.sensors: SensorStatus | None = None
        self.battery = Battery.from_params(params)
        self._offboard: OffboardFilter | None = None
        self._offboard_target: OffboardTarget | None = None
        self._takeoff_alt_m: float | None = None  # of the last NAV_TAKEOFF (None: MIS_TAKEOFF_ALT)
        self._t_us = 0
        self._last_setpoint: Setpoint | None = None
        self._controller_key: tuple | None = None  # what ``_controller`` was chosen for
        self._controller = ""

    # ================================================================ the parts' state, read
    armed = property(lambda self: self.modes.armed)
    mode = property(lambda self: self.modes.mode)
    flying = property(lambda self: self.modes.flying)
    position_lost = property(lambda self: self.failsafe.position_lost)
    mission = property(lambda self: self.runner.items)
    mission_seq = property(lambda self: self.runner.seq)
    mission_state = property(lambda self: self.runner.state)

    @property
    def time_scale(self) -> float:
        return self.failsafe.time_scale

    @time_scale.setter
    def time_scale(self, value: float) -> None:
        self.failsafe.time_scale = value

    # ================================================================ runtime side
    def setpoint(self, t_us: int, est: StateEstimate) -> Setpoint:
        """SetpointSource: the reference to fly now (cheap: samples the current trajectory)."""
        modes = self.modes  # (read directly: this runs at the control rate)
        armed = modes.armed and modes.flying
        if self.runner.flying:
            ctrl, ref = self.runner.setpoint(t_us)
            return setpoint_of(ctrl, ref, armed)
        if modes.mode is Mode.OFFBOARD and self._offboard is not None:
            ref = self._offboard.step(t_us)
        else:
            ref = self.moves.sample(t_us)
        ctrl = self.controller_name()
        last = self._last_setpoint
        if last is not None and last.ref is ref and last.controller == ctrl and last.armed == armed:
            return last  # a hold or a finished move: the same reference object every tick
        self._last_setpoint = last = Setpoint(controller=ctrl, ref=ref, armed=armed)
        return last

    def controller_name(self) -> str:
        """The controller of the commander's own moves (trajectories), from QS_CTRL;
        QS_CTRL_GND near the ground (take-off climbs and landings).

        Asked at the control rate, it changes only with what it is a function of: the
        parameters (their ``version``), the move (a frozen step) and the position loss."""
        key = (self.params.version, self.moves.step, self.failsafe.position_lost)
        if key != self._controller_key:
            self._controller_key, self._controller = key, self._choose_controller()
        return self._controller

    def _choose_controller(self) -> str:
        choice = self.params.controller_choice()
        if self.moves.taking_off or self.moves.landing:
            choice = self.params.controller_choice("QS_CTRL_GND")
        if self.position_lost:
            # the descent without a fix, whatever QS_CTRL says: the PID holds level and flies
            # z on the baro; GPI and TFL close their loops on position, which now dead-reckons
            # away (failsafe.py; README "Which controller flies what")
            return "pid"
        name = controller_for(choice, RefKind.TRAJECTORY)
        assert name is not None  # every choice flies trajectories (control/registry.py)
        return name

    def reference(self, t_us: int) -> FlatReference:
        if self.runner.flying:
            return self.runner.reference(t_us, self.est)
        if self.mode is Mode.OFFBOARD and self._offboard is not None:
            return self._offboard.step(t_us)
        return self.moves.sample(t_us)

    def update(self, t_us: int, est: StateEstimate, on_ground: bool, sensors: SensorStatus | None,
               thrust_n: float) -> None:
        """Timers, failsafes, landing detection and step sequencing (a few tens of Hz)."""
        dt = max(0.0, (t_us - self._t_us) * 1e-6)
        self._t_us = self.moves.now_us = t_us
        self.est = est
        self.sensors = sensors
        self.on_ground = on_ground
        self.battery.read(self.params).step(dt, thrust_n, self.armed)
        self._check_landing(t_us, est, on_ground)
        fs = self.failsafe
        if self.armed:
            self._react(fs.link_loss(t_us, flying=self.flying), t_us)
            if self.mode is Mode.OFFBOARD and not fs.offboard_fresh(t_us):
                self.say(Severity.CRITICAL, "Offboard setpoints lost: holding")
                self._enter(Mode.HOLD, t_us)
            self._react(fs.geofence(est), t_us)
            fs.battery(self.battery.soc)
        self._react(fs.position(est, flying=self.flying, landing=self.mode is Mode.LAND and self.moves.landing), t_us)
        self._sequence(t_us, est)

    def fault(self, t_us: int, reason: str) -> None:
        """An internal error in guidance: drop every plan and hold where the vehicle is."""
        self.runner.stop()
        self._offboard = None
        self.moves.clear()
        if self.est is not None:
            self._hold_under_vehicle(t_us)
        self.modes.mode = Mode.HOLD
        self.runner.pause()
        self.say(Severity.CRITICAL, f"Guidance fault, holding: {reason}"[:200])

    def drain_events(self) -> list[Event]:
        ev = list(self._events)
        self._events.clear()  # the parts hold this list: empty it in place
        return ev

    def say(self, severity: Severity, text: str) -> None:
        self._events.append(StatusText(severity, text))

    # ================================================================ derived state
    @property
    def landed_state(self) -> LandedState:
        m = self.moves
        return self.modes.landed_state(on_ground=self.on_ground, taking_off=m.taking_off, landing=m.landing)

    def _satisfied(self) -> frozenset[Need]:
        s = {Need.HOME}
        if self.mission:
            s.add(Need.MISSION)
        if self.est is None or self.est.position_valid:
            s.add(Need.POSITION)
        if self.flying:
            s.add(Need.AIRBORNE)
        if self.failsafe.offboard_fresh(self._t_us):
            s.add(Need.OFFBOARD_STREAM)
        return frozenset(s)

    def prearm_reason(self) -> str | None:
        """None when arming is allowed, else why not (also SYS_STATUS PREARM_CHECK)."""
        return self.modes.prearm_reason(self.est, self.sensors, self.battery.soc)

    # ================================================================ requests (from the link)
    def arm(self, t_us: int, *, force: bool = False) -> Reply:
        if self.armed:
            return OK
        if not force:
            refusal = self.modes.arm_refusal(on_ground=self.on_ground, prearm=self.prearm_reason(),
                                             has_mission=bool(self.mission))
            if refusal:
                return self._deny(*refusal)
        self.modes.set_armed(True)
        self.failsafe.on_arm()
        self.say(Severity.INFO, "Armed")
        self._enter(self.mode, t_us)  # Takeoff/Mission/Offboard start flying on arm
        return OK

    def disarm(self, t_us: int, *, force: bool = False, reason: str = "") -> Reply:
        if not self.armed:
            return OK
        if self.flying and not self.on_ground and not force:
            return self._deny("Disarming denied: not landed")
        self.modes.set_armed(False)
        self.runner.stop()
        self.moves.clear()
        self._hold_here(t_us)
        self.say(Severity.INFO, f"Disarmed{(' (' + reason + ')') if reason else ''}")
        return OK

    def set_mode(self, mode: Mode, t_us: int) -> Reply:
        if mode is self.mode and mode not in (Mode.TAKEOFF, Mode.LAND, Mode.RTL, Mode.HOLD):
            return OK
        refusal = self.modes.mode_refusal(mode, self._satisfied(), position_lost=self.position_lost)
        if refusal:
            return self._deny(*refusal)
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
            self.modes.landed_t_us = t_us  # already on the ground: disarm after COM_DISARM_LAND
        return OK

    def start_mission(self, t_us: int, first: int | None = None) -> Reply:
        if not self.mission:
            return self._deny("Mission start denied: no mission")
        r = self.runner
        if first is not None and 0 <= first < len(self.mission):
            r.seq = first
        if r.state is MissionState.COMPLETE:
            r.seq = 0 if first is None else r.seq
        if self.mode is not Mode.MISSION:
            return self.set_mode(Mode.MISSION, t_us)
        self._enter(Mode.MISSION, t_us)  # restart from mission_seq
        return OK

    def set_mission(self, items: Sequence[MissionItem], t_us: int, planned: Planned | None = None) -> None:
        """A new mission was accepted by the mission server (the old one is replaced);
        ``planned`` is its plan made at upload, if any."""
        self.runner.set_items(items)
        self.handoff.planned = planned
        self.moves.speed_override_m_s = None
        if self.mode is Mode.MISSION:
            self._enter(Mode.HOLD, t_us)
            self.say(Severity.WARNING, "Mission changed: holding")

    def set_mission_current(self, seq: int, t_us: int) -> Reply:
        if not 0 <= seq < len(self.mission):
            return self._deny(f"Mission item {seq} does not exist ({len(self.mission)} items)")
        self.runner.seq = seq
        if self.mode is Mode.MISSION and self.armed:
            self._enter(Mode.MISSION, t_us)
        elif self.mission_state is MissionState.COMPLETE:
            self.runner.state = MissionState.PAUSED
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
        self.moves.speed_override_m_s = speed_m_s
        return OK

    def on_gcs_heartbeat(self, t_us: int) -> None:
        self.failsafe.on_gcs_heartbeat(t_us)

    def on_offboard_target(self, t_us: int, target: OffboardTarget) -> None:
        self._offboard_target = target
        self.failsafe.offboard_t_us = t_us
        if self._offboard is not None:
            self._offboard.target = target

    # ================================================================ internals
    def _deny(self, text: str, result: Result = Result.DENIED) -> Reply:
        self.say(Severity.CRITICAL, text)
        return Reply(result, text)

    # ---------------------------------------------------------------- planning off the loop
    plan_wanted = property(lambda self: self.handoff.wanted)  # the request the start waits for

    def plan_request(self, items: Sequence[MissionItem] | None = None) -> PlanRequest:
        """The daemon's request to plan ``items`` (default: the stored mission) from item 0."""
        m = self.mission if items is None else tuple(items)
        start = self._ref_end() if self.flying else ground_start(m[0] if m else None, self.est, self.home, self.params)
        return plan_request(m, 0, start, home=self.home, model=self.model, params=self.params)

    def offer_plan(self, planned: Planned, t_us: int) -> None:
        """A plan made off the loop: kept for the start, or flown now if the start waits for it."""
        if self.handoff.offer(planned):
            self._fly(planned, t_us)

    def _ref_end(self) -> tuple[Vec3, float]:
        """Where the current reference is now (new moves start here)."""
        ref = self.reference(self._t_us)
        return ref.pos_ned_m, ref.yaw_rad

    def _hold_here(self, t_us: int) -> None:
        pos, yaw = self._ref_end() if self.flying else estimated_pose(self.est)
        self.moves.hold(pos, yaw, t_us)

    def _plan(self, t_us: int, steps: list[Step]) -> None:
        self._after_moves(self.moves.plan(t_us, steps), t_us)

    def _after_moves(self, progress: Progress, t_us: int) -> None:
        if progress is Progress.START_PLAN:
            self._start_plan(t_us)
        elif progress is Progress.DONE and self.mode is Mode.TAKEOFF:
            self.modes.mode = Mode.HOLD  # PX4: Takeoff ends in Hold
            self.say(Severity.INFO, "Takeoff complete: holding")

    def _react(self, reaction: Reaction | None, t_us: int) -> None:
        if reaction is not None:
            self._failsafe(reaction.action, t_us, reaction.why)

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

    # ---------------------------------------------------------------- the one place a mode changes
    def _enter(self, mode: Mode, t_us: int) -> None:
        """Leave the previous mode's task where its setpoint is now and activate ``mode``'s
        task from there (its needs were checked first: ``ModeMachine.mode_refusal``)."""
        previous = self.mode
        self.handoff.wanted = None  # a plan still being made for a start is not flown now
        handover = self.reference(self._t_us)  # the previous task's last setpoint
        moving = self.flying and math.hypot(*handover.vel_ned_m_s) > 0.3
        if self.runner.flying or (previous is Mode.OFFBOARD and self._offboard is not None):
            # leave the planned mission / the offboard reference where it is now: every new
            # move starts there (no jump back to an older reference), braking if it moves
            self.runner.stop()
            self._offboard = None
            self.moves.freeze(handover, t_us)
        self.modes.mode = mode
        if previous is Mode.MISSION and mode is not Mode.MISSION:
            self.runner.pause()
        if previous is not mode:
            self.say(Severity.INFO, f"Mode {mode.value}")
        self.moves.clear()
        if mode is not Mode.OFFBOARD:
            self._offboard = None
        if not self.armed:
            self._hold_here(t_us)
            return
        # a moving reference first brakes to rest; what the task flies is planned from there
        _TASKS[mode](self, t_us, [Stop()] if moving else [])

    # one task per mode, activated by _enter with the brake (if any) to fly first
    def _task_hold(self, t_us: int, brake: list[Step]) -> None:
        if brake:
            self._plan(t_us, brake)
        else:
            self._hold_here(t_us)

    def _task_takeoff(self, t_us: int, brake: list[Step]) -> None:
        alt = self._takeoff_alt_m or self.params.get("MIS_TAKEOFF_ALT")
        self._start_flying(t_us)
        self._plan(t_us, brake + [Then(lambda: climb_steps(self._ref_end()[0], alt))])

    def _task_land(self, t_us: int, brake: list[Step]) -> None:
        if not self.flying:
            self._hold_here(t_us)
            return
        self._plan(t_us, brake + [Then(lambda: land_steps(self._ref_end()[0], self.position_lost))])

    def _task_rtl(self, t_us: int, brake: list[Step]) -> None:
        self._plan(t_us, brake + [Then(lambda: rtl_steps(self._ref_end()[0], self.params))])

    def _task_mission(self, t_us: int, brake: list[Step]) -> None:
        """On the ground, the climb first (QS_CTRL_GND's); then the plan from mission_seq."""
        self.runner.state = MissionState.ACTIVE
        steps = list(brake)
        if not self.flying:
            self._start_flying(t_us)
            first = self.mission[self.mission_seq] if self.mission else None
            end = self._ref_end()[0]
            if first is not None and first.command == Cmd.NAV_TAKEOFF:
                # the ground phase is flown by QS_CTRL_GND; the plan starts in the air
                steps += climb_steps(end, -min(item_ned(first, self.home, end)[2], -0.5))
            else:  # PX4: a mission started on the ground climbs to MIS_TAKEOFF_ALT first
                steps += climb_steps(end, self.params.get("MIS_TAKEOFF_ALT"))
        self._plan(t_us, steps + [StartPlan()])

    def _task_offboard(self, t_us: int, brake: list[Step]) -> None:
        pos, yaw = self._ref_end() if self.flying else estimated_pose(self.est)
        f = OffboardFilter.from_params(pos, yaw, self.params)
        if self._offboard_target is not None:
            f.target = self._offboard_target
        f.step(t_us)
        self._offboard = f
        self._start_flying(t_us)

    def _start_flying(self, t_us: int) -> None:
        if self.modes.start_flying():
            self._hold_under_vehicle(t_us)

    def _hold_under_vehicle(self, t_us: int) -> None:
        """Hold where the vehicle is, never below the ground (the reference must not pull it down)."""
        pos, yaw = estimated_pose(self.est)
        self.moves.hold((pos[0], pos[1], min(pos[2], 0.0)), yaw, t_us)

    def _start_plan(self, t_us: int) -> None:
        """Fly the mission from mission_seq and from where the reference is (plan_handoff.py)."""
        off, items = self.runner.remaining()
        req = plan_request(items, off, self._ref_end(), home=self.home, model=self.model, params=self.params)
        ans = self.handoff.answer_for(req)
        if ans is None:  # the daemon plans it in its worker (offer_plan)
            self.say(Severity.INFO, "Planning the mission")
            return
        self._fly(ans, t_us)

    def _fly(self, ans: Planned, t_us: int) -> None:
        if ans.plan is None:
            self.say(Severity.CRITICAL, f"Mission not flyable: {ans.refusal}")
            self._enter(Mode.HOLD, t_us)
            return
        for line in ans.plan.statustexts:
            self.say(Severity.NOTICE, line)
        self.runner.start(ans.plan, ans.request.offset, t_us)

    # ---------------------------------------------------------------- each update
    def _check_landing(self, t_us: int, est: StateEstimate, on_ground: bool) -> None:
        m = self.modes
        if not m.armed:
            return
        if m.flying and self.moves.landing and m.touched_down(est, on_ground):
            m.landed(t_us)
            mission = self.mode is Mode.MISSION
            self.say(Severity.INFO, "Landing detected: mission finished" if mission else "Landing detected")
            self.moves.clear()
            self._hold_here(t_us)
            if mission:
                self.runner.state = MissionState.COMPLETE
        if m.disarm_due(t_us):
            self.disarm(t_us, reason="landed")
            m.landed_t_us = None
            if self.mode is not Mode.MISSION:
                m.mode = Mode.HOLD

    def _sequence(self, t_us: int, est: StateEstimate) -> None:
        if self.handoff.wanted is not None:
            return  # holding where the climb ended until the worker's plan comes (offer_plan)
        if self.runner.flying:
            outcome = self.runner.update(t_us, est, on_ground=self.on_ground, flying=self.flying)
            if outcome is Outcome.LAND_NOW:
                pos, yaw = self.runner.land_from  # the plan is dropped: hold its end, land from there
                self.moves.hold(pos, yaw, t_us)
                self._plan(t_us, [Land()])
            elif outcome is Outcome.LANDED:
                self.modes.landed(t_us)
            return
        self._after_moves(self.moves.update(t_us, est), t_us)


_TASKS = {Mode.HOLD: Commander._task_hold, Mode.POSITION: Commander._task_hold, Mode.TAKEOFF: Commander._task_takeoff,
          Mode.LAND: Commander._task_land, Mode.RTL: Commander._task_rtl, Mode.MISSION: Commander._task_mission,
          Mode.OFFBOARD: Commander._task_offboard}  # one task per mode (PX4's flight tasks)
