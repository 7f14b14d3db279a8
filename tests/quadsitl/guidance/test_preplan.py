"""Plans made ahead (issue 17): joined to where the vehicle really starts, or made again;
made in the worker process and taken back in pieces, identical to planning in place."""

from __future__ import annotations

import math
import os
import time

from mission.feasibility import Limits
from mission.geo import GeoPoint
from mission.mavlink_items import Cmd, Frame, MissionItem
from quadsitl.guidance.mission import MissionParams, plan_mission
from quadsitl.guidance.preplan import JOIN_RADIUS_M, PlanRequest, joined, plan_answer
from quadsitl.runtime.planner import PlannerWorker

HOME = GeoPoint(lat_deg=47.3977418, lon_deg=8.5455939, alt_amsl_m=488.0)
LIM = Limits(mass_kg=1.5, max_thrust_n=30.0)


def _items() -> tuple[MissionItem, ...]:
    pts = [(10.0, 0.0, 5.0), (10.0, 10.0, 6.0), (0.0, 10.0, 5.0), (0.0, 0.0, 5.0)]
    out = [MissionItem(seq=0, frame=Frame.GLOBAL_RELATIVE_ALT_INT, command=Cmd.NAV_TAKEOFF, z=5.0)]
    out += [MissionItem(seq=i + 1, frame=Frame.LOCAL_NED, command=Cmd.NAV_WAYPOINT, x=round(n * 1e4), y=round(e * 1e4),
                        z=-alt, param1=1.0 if i == 1 else 0.0) for i, (n, e, alt) in enumerate(pts)]
    out.append(MissionItem(seq=len(out), frame=Frame.MISSION, command=Cmd.NAV_LAND))
    return tuple(out)


def _req(start=(0.0, 0.0, -5.0), yaw=0.0, **prm) -> PlanRequest:
    return PlanRequest(items=_items(), home=HOME, limits=LIM, params=MissionParams(**prm), start_pos_ned_m=start,
                       start_yaw_rad=yaw)


def _samples(plan, t0: float = 0.0, n: int = 300) -> list:
    return [plan.setpoint(t0 + plan.duration_s * k / n) for k in range(n + 1)]


def test_a_plan_for_the_same_start_is_flown_as_made():
    ans = plan_answer(_req())
    assert joined(ans, _req()) is ans.plan


def test_a_nearby_start_is_joined_by_a_short_move_then_the_same_plan():
    ans = plan_answer(_req())
    start = (0.3, -0.2, -5.1)
    plan = joined(ans, _req(start=start, yaw=0.1))
    assert plan is not None and len(plan.pieces) == len(ans.plan.pieces) + 1
    move = plan.pieces[0]
    assert math.dist(plan.setpoint(0.0)[1].pos_ned_m, start) < 1e-12
    assert math.dist(move.body.sample(move.duration_s).pos_ned_m, ans.plan.setpoint(0.0)[1].pos_ned_m) < 1e-12
    dt = move.duration_s
    assert [(s, t + dt) for s, t in ans.plan.reached] == list(plan.reached)
    for k in range(201):  # the same plan after the move (times differ by dt's rounding only)
        t = ans.plan.duration_s * k / 200
        (c1, r1), (c2, r2) = plan.setpoint(dt + t), ans.plan.setpoint(t)
        assert c1 == c2 and math.dist(r1.pos_ned_m, r2.pos_ned_m) < 1e-9 and abs(r1.yaw_rad - r2.yaw_rad) < 1e-9


def test_a_far_start_or_other_parameters_are_planned_again():
    ans = plan_answer(_req())
    assert joined(ans, _req(start=(JOIN_RADIUS_M + 0.5, 0.0, -5.0))) is None
    assert joined(ans, _req(yaw=math.radians(40.0))) is None
    assert joined(ans, _req(cruise_speed_m_s=3.0)) is None


def test_an_unflyable_mission_is_an_answer_naming_the_item():
    items = _items()
    bad = items[:2] + (MissionItem(seq=2, frame=Frame.MISSION, command=Cmd.NAV_LAND),
                       MissionItem(seq=3, frame=Frame.LOCAL_NED, command=Cmd.NAV_WAYPOINT, x=10, y=10, z=-5.0))
    req = PlanRequest(items=bad, home=HOME, limits=LIM, params=MissionParams(), start_pos_ned_m=(0.0, 0.0, -5.0),
                      start_yaw_rad=0.0)
    ans = plan_answer(req)
    assert ans.plan is None and ans.error_seq == 3 and "landing" in ans.error


def test_the_worker_process_plans_exactly_what_planning_here_gives():
    req = _req()
    here = plan_mission(req.items, home=HOME, limits=LIM, params=req.params, start_pos_ned_m=req.start_pos_ned_m,
                        start_yaw_rad=0.0)
    w = PlannerWorker()
    try:
        w.submit(req)
        ans = None
        deadline = time.monotonic() + 120.0
        while ans is None and time.monotonic() < deadline:
            ans = w.poll(0.001, time.monotonic)  # a millisecond of unpickling per call, as the daemon does
            time.sleep(0.01)
        assert ans is not None and ans.request is req and ans.plan is not None, ans
        assert ans.cpu_s > 0.0
        assert _samples(ans.plan) == _samples(here) and ans.plan.reached == here.reached
    finally:
        w.close()


def test_a_killed_worker_refuses_that_plan_and_the_next_gets_a_new_one():
    import os
    import signal

    w = PlannerWorker()
    try:
        w.warm.result(timeout=120.0)
        (pid,) = list(w._pool._processes)
        os.kill(pid, signal.SIGKILL)
        answers = []
        for req in (_req(), _req()):
            w.submit(req)
            ans, deadline = None, time.monotonic() + 120.0
            while ans is None and time.monotonic() < deadline:
                ans = w.poll(0.001, time.monotonic)
                time.sleep(0.01)
            answers.append(ans)
        assert answers[0] is not None and answers[0].plan is None and "planner failed" in answers[0].error
        assert answers[1] is not None and answers[1].plan is not None  # a new worker planned it
    finally:
        w.close()


def test_the_worker_leaves_with_a_killed_daemon_and_holds_none_of_its_output():
    """A daemon killed with SIGKILL: its planner worker ends too, and the daemon's stdout pipe
    reaches EOF (a worker holding it open kept a reader waiting forever)."""
    import signal
    import subprocess
    import sys

    code = ("from quadsitl.runtime.planner import PlannerWorker\n"
            "w = PlannerWorker(); w.warm.result(timeout=120)\n"
            "print('warm', list(w._pool._processes)[0], flush=True)\n"
            "import time; time.sleep(60)\n")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE, stderr=subprocess.STDOUT, text=True)
    try:
        line = proc.stdout.readline()
        assert line.startswith("warm"), line
        worker = int(line.split()[1])
        proc.send_signal(signal.SIGKILL)
        proc.wait(timeout=10)
        import threading

        reader = threading.Thread(target=proc.stdout.read, daemon=True)  # returns at EOF
        reader.start()
        reader.join(timeout=15.0)
        assert not reader.is_alive(), "the daemon's output pipe is still held open"
        deadline = time.monotonic() + 10.0
        while time.monotonic() < deadline:
            try:
                os.kill(worker, 0)
            except ProcessLookupError:
                break
            time.sleep(0.1)
        else:
            raise AssertionError("the planner worker outlived its daemon")
    finally:
        if proc.poll() is None:
            proc.kill()
