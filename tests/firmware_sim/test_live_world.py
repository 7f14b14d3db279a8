"""The world changed while running: wind replaced mid-run, faults added and cleared, noise scaled.

Each change acts from the simulator's current instant on and repeats exactly for the same
changes at the same instants (seeded generators, never the global one).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim.bus import (
    ActuatorCommand,
    RotorThrustLoss,
    SensorDelayed,
    SensorDropout,
    SensorGarbage,
    SensorId,
    SensorIntermittent,
    SensorSlow,
)
from firmware_sim.environment import DrydenConfig, GustConfig, WindConfig, WindModel
from firmware_sim.profile import load_vehicle_profile
from firmware_sim.simulator import Simulator


@pytest.fixture(scope="module")
def iris():
    return load_vehicle_profile("iris")


def advance(sim: Simulator, seconds: float, sensors=(SensorId.POSITION, SensorId.BARO)) -> dict:
    """Step the resting vehicle (rotors idle) and collect what each sensor delivers."""
    out: dict[SensorId, list] = {s: [] for s in sensors}
    idle = ActuatorCommand(t_us=0, rotor_thrust_n=(0.0,) * len(sim.profile.rotors))
    end = sim.t_us + round(seconds * 1e6)
    while sim.t_us < end:
        t = sim.t_us
        for sid in sensors:
            s = sim.poll(sid, t)
            if s is not None:
                out[sid].append(s)
        sim.step_physics(t, idle)
    return out


def test_set_wind_acts_from_now_and_gusts_use_absolute_time(iris) -> None:
    sim = Simulator(iris, seed=3)
    advance(sim, 1.0)
    assert sim.truth.wind_ned_m_s == (0.0, 0.0, 0.0)
    gust = GustConfig(start_s=2.0, duration_s=1.0, peak_ned_m_s=(0.0, 4.0, 0.0))
    sim.set_wind(WindConfig(steady_ned_m_s=(1.0, 0.0, 0.0), gusts=(gust,)))
    advance(sim, 0.5)  # t = 1.5 s: steady only
    assert sim.truth.wind_ned_m_s == pytest.approx((1.0, 0.0, 0.0))
    advance(sim, 1.0)  # t = 2.5 s: the gust's peak
    assert sim.truth.wind_ned_m_s == pytest.approx((1.0, 4.0, 0.0), abs=1e-3)


def test_turbulence_started_mid_run_has_its_intensity_and_repeats() -> None:
    cfg = WindConfig(dryden=DrydenConfig(intensity_m_s=1.5, length_scale_m=20.0, update_hz=10.0))
    start_us = 10**12  # ~11.6 days in: the filter starts there, it does not replay from 0

    def run() -> np.ndarray:
        model = WindModel(cfg, np.random.default_rng(4), start_us=start_us)
        return np.array([model.wind_ned(start_us + k * 400_000) for k in range(5_000)])

    a, b = run(), run()
    np.testing.assert_array_equal(a, b)
    assert a[:, 0].std() == pytest.approx(1.5, rel=0.1)


def test_dropout_added_and_cleared_at_runtime_sets_health(iris) -> None:
    sim = Simulator(iris, seed=1)
    advance(sim, 1.0)
    t_fault = sim.t_us
    sim.add_fault(SensorDropout(sensor=SensorId.POSITION, start_us=t_fault))
    got = advance(sim, 1.0)
    # what was measured before the fault is still delivered after its latency, nothing since
    assert [s.t_us for s in got[SensorId.POSITION] if s.t_us >= t_fault] == []
    assert SensorId.POSITION not in sim.sensor_status.healthy
    sim.clear_sensor_faults(SensorId.POSITION)
    assert SensorId.POSITION in sim.sensor_status.healthy
    got = advance(sim, 1.0)
    assert len(got[SensorId.POSITION]) == pytest.approx(iris.sensors.gps.rate_hz, abs=1)


def test_garbage_values_leave_the_truth_and_mark_unhealthy(iris) -> None:
    sim = Simulator(iris, seed=1)
    sim.add_fault(SensorGarbage(sensor=SensorId.BARO, start_us=0))
    alts = [s.alt_m for s in advance(sim, 2.0)[SensorId.BARO]]
    assert SensorId.BARO not in sim.sensor_status.healthy
    assert np.std(alts) > 100.0  # uniform over ±1 km, the vehicle rests at 0 m


def test_slow_and_intermittent_shape_the_delivery(iris) -> None:
    rate = iris.sensors.baro.rate_hz
    slow = Simulator(iris, seed=1)
    slow.add_fault(SensorSlow(sensor=SensorId.BARO, start_us=0, rate_divisor=10))
    n_slow = len(advance(slow, 10.0)[SensorId.BARO])
    assert n_slow == pytest.approx(10.0 * rate / 10, abs=1)
    assert SensorId.BARO in slow.sensor_status.healthy

    inter = Simulator(iris, seed=1)
    inter.add_fault(SensorIntermittent(sensor=SensorId.BARO, start_us=0, drop_probability=0.5))
    n = len(advance(inter, 20.0)[SensorId.BARO])
    assert n == pytest.approx(0.5 * 20.0 * rate, rel=0.1)
    assert SensorId.BARO not in inter.sensor_status.healthy


def test_delayed_samples_arrive_extra_latency_later(iris) -> None:
    def arrival_us(sim: Simulator) -> int:
        idle = ActuatorCommand(t_us=0, rotor_thrust_n=(0.0,) * len(iris.rotors))
        while True:
            t = sim.t_us
            if sim.poll(SensorId.BARO, t) is not None:
                return t
            sim.step_physics(t, idle)

    plain = Simulator(iris, seed=1)
    late = Simulator(iris, seed=1)
    late.add_fault(SensorDelayed(sensor=SensorId.BARO, start_us=0, extra_latency_us=300_000))
    assert arrival_us(late) - arrival_us(plain) == 300_000


def test_noise_scale_scales_sigma(iris) -> None:
    def baro_std(k: float) -> float:
        sim = Simulator(iris, seed=9)
        sim.set_noise_scale(k)
        alts = [s.alt_m for s in advance(sim, 60.0, sensors=(SensorId.BARO,))[SensorId.BARO]]
        return float(np.std(np.diff(alts)))  # differences: the drift's walk barely counts

    s1, s2 = baro_std(1.0), baro_std(2.0)
    assert s2 / s1 == pytest.approx(2.0, rel=0.02)
    assert baro_std(0.0) == 0.0
    with pytest.raises(ValueError):
        Simulator(iris).set_noise_scale(math.nan)


def test_rotor_loss_at_runtime_and_refused_index(iris) -> None:
    sim = Simulator(iris, seed=1, initial_pos_ned_m=(0.0, 0.0, -10.0))
    cmd = ActuatorCommand(t_us=0, rotor_thrust_n=(4.0,) * 4)
    for _ in range(200):
        sim.step_physics(sim.t_us, cmd)
    sim.set_rotor_loss(2, 0.2)
    for _ in range(200):
        sim.step_physics(sim.t_us, cmd)
    thrust = sim.truth.rotor_thrust_n
    assert thrust[2] == pytest.approx(0.8 * thrust[0], rel=1e-6)
    with pytest.raises(ValueError):
        sim.set_rotor_loss(4, 0.5)
    with pytest.raises(ValueError):
        sim.add_fault(RotorThrustLoss(rotor_index=0, fraction=1.5, start_us=0))
