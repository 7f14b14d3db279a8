"""Engagement, limits and the governor of the GPI controller, on the project's simulator (Iris)."""

from __future__ import annotations

import dataclasses
import math
import sys
from pathlib import Path

import pytest

from firmware_sim.rotations import quat_from_euler
from mission.trajectory_specs import trajectory_from_spec
from quadsitl.control.allocation import Allocator
from quadsitl.control.base import ControlStatus
from quadsitl.control.gpi import make

sys.path.insert(0, str(Path(__file__).parents[1]))
from plant import IRIS, Plant, model_of, scaled

DT = 0.002
MODEL = model_of(IRIS)


def _fly(ctrl, plant, traj, t_end_s, thrust0_n, watch=None):
    """The controller at 500 Hz on the simulator's truth, from rotors delivering ``thrust0_n``."""
    alloc = Allocator(MODEL)
    cmd = [thrust0_n / len(MODEL.rotors)] * len(MODEL.rotors)
    plant.spin(cmd)
    out = None
    for k in range(round(t_end_s * 1000)):
        t_us = k * 1000
        if k % 2 == 0:
            est = plant.estimate(t_us)
            ref = traj.sample(t_us * 1e-6)
            if out is None:
                ctrl.engage(t_us, est, sum(cmd))
            out = ctrl.step(t_us, est, ref)
            if watch is not None:
                watch(t_us, out)
            cmd = alloc.allocate(out.wrench)
        plant.step(cmd)
    return out


def test_engagement_in_flight_is_bumpless():
    # Given a vehicle cruising and tilted under another controller, at 1.03 × its weight
    model = MODEL
    ctrl = make(model, {}, DT)
    plant = Plant(pos=(0.0, 0.0, -3.0), q=quat_from_euler(0.05, -0.08, 0.7), vel=(1.0, -0.5, 0.2))
    traj = trajectory_from_spec({"kind": "hover", "pos_ned_m": [0.4, 0.2, -3.1], "yaw_rad": 0.7})
    thrusts = []
    _fly(ctrl, plant, traj, 0.02, 1.03 * model.weight_n, lambda t, o: thrusts.append(o.wrench.thrust_n))
    # Then the first command is the thrust it had, and it moves on smoothly
    # (flown: 1.6e-5 off, steps of 0.05 % of the weight)
    assert thrusts[0] == pytest.approx(1.03 * model.weight_n, rel=5e-5)
    assert max(abs(b - a) for a, b in zip(thrusts, thrusts[1:])) < 0.0015 * model.weight_n


def test_engagement_during_an_attitude_wobble_stays_near_the_reference():
    # Given a vehicle handed over mid-wobble (another controller's hover: tilted 3°, rolling
    # at 0.7 rad/s, i.e. 7 m/s³ of jerk), on the gps preset with a slow (2 rad/s) position
    # return, where carrying the acceleration and jerk along it shows most
    model = MODEL
    target = (0.0, 0.0, -5.0)
    worst = {}
    for fast_rad_s in (None, 6.0):
        ctrl = make(model, {"preset": "gps", "governor_rad_s": 2.0, "governor_fast_rad_s": fast_rad_s}, DT)
        plant = Plant(pos=target, q=quat_from_euler(0.04, 0.05, 0.0), w=(-0.7, 0.4, 0.0))
        err = [0.0]

        def watch(t_us, out, plant=plant, err=err):
            err[0] = max(err[0], math.dist(plant.pos, target))

        hover = trajectory_from_spec({"kind": "hover", "pos_ned_m": list(target)})
        _fly(ctrl, plant, hover, 6.0, model.weight_n, watch)
        worst[fast_rad_s] = err[0]
    # Then the anchored acceleration and jerk die out fast instead of being carried along
    # the slow position return (one rate for all four: a quarter of a metre away)
    # (flown: 1.9 cm against 24 cm)
    assert worst[6.0] < 0.05 and worst[6.0] < 0.2 * worst[None], worst


@pytest.mark.parametrize("offset", [(1.5, 0.0, 0.0), (1.0, -1.0, 1.0), (0.0, 0.0, -1.5)])
def test_large_initial_offset_is_flown_back_without_divergence(offset):
    model = MODEL
    ctrl = make(model, {}, DT)
    target = (0.0, 0.0, -3.0)
    start = tuple(a + b for a, b in zip(target, offset))
    plant = Plant(pos=start)
    tilts = []
    out = _fly(ctrl, plant, trajectory_from_spec({"kind": "hover", "pos_ned_m": list(target)}), 14.0,
               model.weight_n, lambda t, o: tilts.append(abs(plant.q[1]) + abs(plant.q[2])))
    err = math.dist(plant.pos, target)
    assert err < 1e-8  # flown: ≤ 8.5e-11 m
    assert out.status is ControlStatus.OK
    assert max(tilts) < math.sin(model.max_tilt_rad / 2) * 1.5  # stayed within (about) the tilt limit


def test_thrust_limit_is_held_and_reported():
    # A reference climbing at 3 g asks for more than the rotors give: thrust stays at its
    # limit, the status says so, and nothing becomes non-finite.
    model = MODEL
    ctrl = make(model, {"reanchor_error_m": None}, DT)
    plant = Plant(pos=(0.0, 0.0, -3.0))
    traj = trajectory_from_spec({"kind": "waypoints", "points_ned_m": [[0, 0, -3], [0, 0, -13]], "segment_s": [2.0]})
    seen = []
    _fly(ctrl, plant, traj, 1.0, model.weight_n, lambda t, o: seen.append(o))
    assert max(o.wrench.thrust_n for o in seen) <= 0.9 * model.max_total_thrust_n + 1e-9
    assert any(o.status is ControlStatus.SATURATED for o in seen)
    assert all(math.isfinite(v) for o in seen for _, v in o.signals)


def test_signals_are_exposed():
    model = MODEL
    ctrl = make(model, {}, DT)
    plant = Plant(pos=(0.0, 0.0, -2.0))
    out = _fly(ctrl, plant, trajectory_from_spec({"kind": "hover", "pos_ned_m": [0, 0, -2]}), 0.01, model.weight_n)
    names = {n for n, _ in out.signals}
    assert {"v_x", "v_y", "v_z", "v_psi", "u_thrust_n", "u_dot"} <= names


CLIMB_2M = {"kind": "waypoints", "points_ned_m": [[0, 0, -2], [0, 0, -4]], "segment_s": [2.0]}


def _worst_thrust_gap(profile, cfg, t_end_s):
    """Largest |delivered − u| (N) climbing 2 m on ``profile``'s rotors, the model exact,
    between 0.3 s and 0.1 s before ``t_end_s``."""
    model = model_of(profile)
    ctrl = make(model, {**cfg, "torque_lag_lead": False}, DT)
    plant = Plant(profile, pos=(0.0, 0.0, -2.0))
    worst = [0.0]

    def watch(t_us, out):
        if 0.3e6 < t_us < (t_end_s - 0.1) * 1e6:
            worst[0] = max(worst[0], abs(sum(plant.rotor_thrust_n) - ctrl.u))

    _fly(ctrl, plant, trajectory_from_spec(CLIMB_2M), t_end_s, model.weight_n, watch)
    return worst[0]


def test_thrust_lead_undoes_the_rotor_lag():
    # Given rotors with a 12.5 ms lag (up and down), climbing: the thrust the rotors deliver
    # follows the dynamic extension's u much more closely with the lead u + τ u̇ than without.
    profile = scaled(IRIS, time_constant_s=0.0125)
    gaps = {lead: _worst_thrust_gap(profile, {"motor_lag_lead": lead}, 1.8) for lead in (False, True)}
    assert gaps[True] < 0.2 * gaps[False], gaps  # flown: 0.053 N against 0.431 N


def test_slow_side_lead_follows_an_asymmetric_rotor_lag_better():
    # Given rotors spinning up in 15 ms and down in 45 ms, climbing 2 m and stopping (the thrust
    # rises, then falls below the weight to brake): the delivered thrust follows u more closely
    # led by the slower side's constant than by the spin-up one.
    profile = dataclasses.replace(IRIS, rotors=tuple(
        dataclasses.replace(r, time_constant_s=0.015, time_constant_down_s=0.045) for r in IRIS.rotors))
    assert model_of(profile).rotors[0].tau_down_s == 0.045
    gaps = {slow: _worst_thrust_gap(profile, {"motor_lag_slow_side": slow}, 2.4) for slow in (False, True)}
    assert gaps[True] < 0.6 * gaps[False], gaps  # flown: 0.472 N against 0.969 N


@pytest.mark.parametrize("profile", [{"preset": "gps"}, {}])
def test_drag_feed_forward_removes_the_drag_lag_on_a_leg(profile):
    # Given the Iris's linear drag (0.555 N·s/m horizontally; its quadratic drag off, which the
    # feed-forward does not model) and a 10 m leg in 6 s
    model = MODEL
    drag = IRIS.drag.linear_frd_n_s_m
    traj = trajectory_from_spec({"kind": "waypoints", "points_ned_m": [[0, 0, -5], [10, 0, -5]], "segment_s": [6.0]})
    worst = {}
    for ff in (False, True):
        ctrl = make(model, {**profile, "drag_ned_n_s_m": list(drag) if ff else [0.0, 0.0, 0.0]}, DT)
        plant = Plant(scaled(IRIS, drag="linear"), pos=(0.0, 0.0, -5.0))
        err = [0.0]

        def watch(t_us, out, plant=plant, err=err):
            err[0] = max(err[0], math.dist(plant.pos, traj.sample(t_us * 1e-6).pos_ned_m))

        _fly(ctrl, plant, traj, 8.0, model.weight_n, watch)
        worst[ff] = err[0]
    # Then most of the error the compensators leave to the drag (e ≈ (k4/k0) d'') is gone.
    # Flown: 11.0 → 4.1 cm (gps preset), 3.5 → 1.8 cm (default); without drag 0.6 mm. The
    # feed-forward is linear drag along NED, the simulator's acts along the tilted body axes
    # (0.555 N·s/m forward, 0.1 down), so part of it is left.
    assert worst[True] < 0.6 * worst[False], worst
