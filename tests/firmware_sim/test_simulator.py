"""The Simulator facade: its API contract with the runtime, and bit-for-bit reproducibility."""

from __future__ import annotations

import pytest

from firmware_sim.bus import ActuatorCommand, RotorThrustLoss, SensorBiasStep, SensorDropout, SensorId, TrueState
from firmware_sim.environment import DrydenConfig, GustConfig, WindConfig
from firmware_sim.profile import load_vehicle_profile
from firmware_sim.simulator import Simulator

WIND = WindConfig(steady_ned_m_s=(1.0, 0.5, 0.0), dryden=DrydenConfig(intensity_m_s=0.7),
                  gusts=(GustConfig(start_s=0.5, duration_s=0.5, peak_ned_m_s=(0.0, 2.0, 0.0)),))
FAULTS = (SensorDropout(sensor=SensorId.POSITION, start_us=300_000, end_us=400_000),
          SensorBiasStep(sensor=SensorId.BARO, start_us=600_000, bias=(1.0, 0.0, 0.0)),
          RotorThrustLoss(rotor_index=2, fraction=0.1, start_us=900_000))


def fly(seed: int, seconds: float = 1.5) -> list:
    """A short open-loop flight with wind, faults and every sensor; returns everything seen."""
    p = load_vehicle_profile("iris")
    sim = Simulator(p, wind=WIND, faults=FAULTS, seed=seed)
    h = p.hover_thrust_per_rotor_n
    log: list = []
    for k in range(round(seconds * 1000)):
        t = sim.t_us
        for sid in SensorId:
            if t % sim.sensor_period_us(sid) == 0:
                log.append(sim.poll(sid, t))
        T = (1.15 * h, 1.1 * h, 1.12 * h, 1.1 * h) if k < 800 else (0.9 * h,) * 4
        sim.step_physics(t, ActuatorCommand(t_us=t, rotor_thrust_n=T))
        if k % 10 == 0:
            log.append(sim.truth)
    log.extend(sim.drain_events())
    return log


def test_same_seed_is_bit_identical_and_a_different_seed_differs() -> None:
    a, b, c = fly(42), fly(42), fly(43)
    assert a == b
    assert a != c
    # the truth differs too (turbulence is seeded), not only the sensor noise
    ta = [x for x in a if isinstance(x, TrueState)]
    tc = [x for x in c if isinstance(x, TrueState)]
    assert ta != tc


def test_api_periods_and_time_contract() -> None:
    p = load_vehicle_profile("iris")
    sim = Simulator(p, physics_hz=1000)
    assert sim.physics_period_us == 1000
    assert sim.sensor_period_us(SensorId.IMU) == 4000  # delivered at 250 Hz, sampled at 1 kHz
    assert sim.sensor_period_us(SensorId.POSITION) == 100_000
    assert sim.sensor_period_us(SensorId.BARO) == 20_000
    assert sim.sensor_period_us(SensorId.MAG) == 10_000
    with pytest.raises(ValueError, match="simulator is at 0"):
        sim.step_physics(1000, ActuatorCommand(t_us=1000, rotor_thrust_n=(0.0,) * 4))
    with pytest.raises(ValueError, match="rotors"):
        sim.step_physics(0, ActuatorCommand(t_us=0, rotor_thrust_n=(0.0,) * 3))
    sim.step_physics(0, ActuatorCommand(t_us=0, rotor_thrust_n=(0.0,) * 4))
    assert sim.t_us == 1000 and sim.truth.t_us == 1000
    with pytest.raises(ValueError, match="divide"):
        Simulator(p, physics_hz=300)
    # an IMU faster than the physics would measure no new state: refused, not resampled
    with pytest.raises(ValueError, match="imu"):
        Simulator(p, physics_hz=500)


def test_default_seed_comes_from_the_profile() -> None:
    p = load_vehicle_profile("iris")
    a, b = Simulator(p), Simulator(p, seed=p.seed)
    assert a.seed == p.seed
    assert a.poll(SensorId.IMU, 0) == b.poll(SensorId.IMU, 0)


@pytest.mark.parametrize(("fault", "fragment"), [
    (RotorThrustLoss(rotor_index=4, fraction=0.5, start_us=0), "rotor_index"),
    (RotorThrustLoss(rotor_index=0, fraction=1.5, start_us=0), "fraction"),
    (SensorDropout(sensor=SensorId.IMU, start_us=10, end_us=5), "end_us"),
    ("rotor 2 dies", "not a fault"),
])
def test_bad_faults_are_refused_up_front(fault, fragment: str) -> None:
    with pytest.raises(ValueError, match=fragment):
        Simulator(load_vehicle_profile("iris"), faults=(fault,))
