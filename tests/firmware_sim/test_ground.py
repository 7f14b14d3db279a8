"""Ground contact: resting, lift-off, touchdown and hard impacts, and no energy from contact."""

from __future__ import annotations

import math

import pytest

from firmware_sim.bus import ActuatorCommand, GroundEventKind
from firmware_sim.profile import load_vehicle_profile
from firmware_sim.simulator import Simulator


def run(sim: Simulator, thrusts, seconds: float) -> None:
    n = round(seconds * 1e6 / sim.physics_period_us)
    for _ in range(n):
        t = sim.t_us
        sim.step_physics(t, ActuatorCommand(t_us=t, rotor_thrust_n=thrusts))


@pytest.mark.parametrize("fraction_of_weight", [0.0, 0.5, 0.99])
def test_rests_on_the_ground_below_hover_thrust(fraction_of_weight: float) -> None:
    p = load_vehicle_profile("iris")
    sim = Simulator(p)
    assert sim.truth.on_ground
    run(sim, (fraction_of_weight * p.hover_thrust_per_rotor_n,) * 4, 3.0)
    tr = sim.truth
    assert tr.on_ground and tr.pos_ned_m == (0.0, 0.0, 0.0) and tr.vel_ned_m_s == (0.0, 0.0, 0.0)
    # the accelerometer feels the ground carrying the weight
    assert tr.specific_force_frd_m_s2 == pytest.approx((0.0, 0.0, -p.gravity_m_s2))
    assert sim.drain_events() == []


def test_lifts_off_when_thrust_exceeds_weight() -> None:
    p = load_vehicle_profile("iris")
    sim = Simulator(p, initial_yaw_rad=1.0)
    T = (1.2 * p.hover_thrust_per_rotor_n,) * 4
    run(sim, T, 1.0)
    ev = sim.drain_events()
    assert [e.kind for e in ev] == [GroundEventKind.LIFTOFF]
    # motors spin up from rest (τ = 12.5 ms) and pass the weight after τ ln(1.2/0.2) ≈ 22 ms
    assert ev[0].t_us == pytest.approx(0.0125 * math.log(6.0) * 1e6, abs=1100)
    tr = sim.truth
    assert not tr.on_ground and tr.pos_ned_m[2] < -0.5
    # climbing at 0.2 g net (iris drag slows it a little)
    assert -0.2 * p.gravity_m_s2 * 1.0 < tr.vel_ned_m_s[2] < -0.1 * p.gravity_m_s2


@pytest.mark.parametrize(("height_m", "hard"), [(0.1, False), (1.0, True)])
def test_touchdown_reports_impact_speed_and_never_sinks(height_m: float, hard: bool) -> None:
    p = load_vehicle_profile("tfl-paper")  # no drag: falls like a stone
    sim = Simulator(p, initial_pos_ned_m=(0.0, 0.0, -height_m))
    deepest = 0.0
    for _ in range(1000):
        t = sim.t_us
        sim.step_physics(t, ActuatorCommand(t_us=t, rotor_thrust_n=(0.0,) * 4))
        deepest = max(deepest, sim.truth.pos_ned_m[2])
    assert deepest == 0.0
    ev = sim.drain_events()
    kinds = [e.kind for e in ev]
    assert kinds == ([GroundEventKind.TOUCHDOWN, GroundEventKind.HARD_IMPACT] if hard
                     else [GroundEventKind.TOUCHDOWN])
    v_impact = math.sqrt(2.0 * p.gravity_m_s2 * height_m)
    assert ev[0].impact_speed_m_s == pytest.approx(v_impact, abs=p.gravity_m_s2 * 1e-3)
    assert ev[0].t_us == pytest.approx(math.sqrt(2.0 * height_m / p.gravity_m_s2) * 1e6, abs=1001)
    tr = sim.truth
    assert tr.on_ground and tr.vel_ned_m_s == (0.0, 0.0, 0.0)


def test_contact_never_adds_energy_in_a_bouncing_drop() -> None:
    # Given a vehicle dropped with sideways velocity and a spin, mechanical energy after
    # contact is never above what it had before (inelastic contact).
    p = load_vehicle_profile("iris")
    sim = Simulator(p, initial_pos_ned_m=(0.0, 0.0, -0.5), initial_vel_ned_m_s=(1.0, 0.5, 0.0))
    m, g = p.mass_kg, p.gravity_m_s2

    def energy():
        tr = sim.truth
        v2 = sum(v * v for v in tr.vel_ned_m_s)
        w = tr.rate_frd_rad_s
        J = p.inertia_kg_m2
        rot = 0.5 * sum(w[i] * J[i][j] * w[j] for i in range(3) for j in range(3))
        return 0.5 * m * v2 + rot - m * g * tr.pos_ned_m[2]

    e0 = energy()
    e_max_after = -1.0
    for _ in range(1500):
        t = sim.t_us
        sim.step_physics(t, ActuatorCommand(t_us=t, rotor_thrust_n=(0.0,) * 4))
        if sim.truth.on_ground:
            e_max_after = max(e_max_after, energy())
    assert sim.truth.on_ground
    assert 0.0 <= e_max_after <= e0


def test_takeoff_land_cycle_reports_each_transition_once() -> None:
    p = load_vehicle_profile("iris")
    sim = Simulator(p)
    run(sim, (1.3 * p.hover_thrust_per_rotor_n,) * 4, 0.5)
    run(sim, (0.8 * p.hover_thrust_per_rotor_n,) * 4, 3.0)
    kinds = [e.kind for e in sim.drain_events()]
    assert kinds[:2] == [GroundEventKind.LIFTOFF, GroundEventKind.TOUCHDOWN]
    assert sim.truth.on_ground and sim.truth.pos_ned_m[2] == 0.0


def test_start_below_ground_is_refused() -> None:
    with pytest.raises(ValueError, match="below the ground"):
        Simulator(load_vehicle_profile("iris"), initial_pos_ned_m=(0.0, 0.0, 0.1))


@pytest.mark.parametrize("name", ["tfl-paper", "iris"])
def test_vertical_pd_takes_off_and_settles_at_m_g_over_four(name: str) -> None:
    # Given the vehicle on the ground and a test-local altitude PD on the true state,
    # it lifts off, climbs to 2 m and settles with every rotor at m g / 4.
    p = load_vehicle_profile(name)
    sim = Simulator(p)
    m, g = p.mass_kg, p.gravity_m_s2
    for _ in range(15_000):
        t = sim.t_us
        tr = sim.truth
        e = -2.0 - tr.pos_ned_m[2]  # NED: up is −z
        u = m * (g - 4.0 * e + 4.0 * tr.vel_ned_m_s[2])  # total thrust, N (double pole at −2)
        sim.step_physics(t, ActuatorCommand(t_us=t, rotor_thrust_n=(u / 4.0,) * 4))
    tr = sim.truth
    assert [e.kind for e in sim.drain_events()] == [GroundEventKind.LIFTOFF]
    assert tr.pos_ned_m[2] == pytest.approx(-2.0, abs=1e-3)
    assert tr.rotor_thrust_n == pytest.approx((m * g / 4.0,) * 4, rel=1e-3)


def test_touching_down_on_its_side_is_a_hard_impact_even_when_slow() -> None:
    # Given a vehicle dropped from 5 cm rolled 80°, the slow contact still tips it over.
    from firmware_sim.rotations import quat_from_euler

    p = load_vehicle_profile("tfl-paper")
    sim = Simulator(p, initial_pos_ned_m=(0.0, 0.0, -0.05),
                    initial_q_ned_frd=quat_from_euler(1.4, 0.0, 0.0))
    run(sim, (0.0,) * 4, 0.3)
    ev = sim.drain_events()
    assert [e.kind for e in ev] == [GroundEventKind.TOUCHDOWN, GroundEventKind.HARD_IMPACT]
    assert ev[0].impact_speed_m_s < p.ground.hard_impact_speed_m_s
