"""The Simulator facade: its API contract with the runtime, and bit-for-bit reproducibility."""

from __future__ import annotations

import pytest

from firmware_sim.bus import (
    ActuatorCommand,
    FixKind,
    RotorThrustLoss,
    SensorBiasStep,
    SensorDelayed,
    SensorDropout,
    SensorId,
    SensorStuck,
    TrueState,
)
from firmware_sim.environment import DrydenConfig, GustConfig, WindConfig
from firmware_sim.profile import load_vehicle_profile
from firmware_sim.rigid_body import arena_slots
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


def _fly_polled(bound: bool, source: FixKind, split_physics: bool = False) -> list:
    """Take off, fly, land, with faults added mid-run; every sensor polled as the runtime
    does, through the bound pollers (``bound``) or through ``poll`` and the health check;
    ``split_physics``: the raw IMU sample taken in Python after the physics step, as before
    the physics kernel took it (``physics_arena``)."""
    p = load_vehicle_profile("iris")
    sim = Simulator(p, wind=WIND, faults=FAULTS, seed=5, position_source=source)
    if split_physics:
        # the step as the simulator took it before its arena kernel: the compiled physics step
        # on tuples, then the raw sample added to the sums in Python (SensorBus.imu_raw)
        physics, n = sim._physics, len(p.rotors)
        o_r, o_l, o_m, o_f, o_t, _ = arena_slots(n)

        def physics_then_raw(a, cmd, wn, we, wd, dt, take, ground):
            s, st, loss = (tuple(a[i:j].tolist()) for i, j in ((0, 13), (o_r, o_l), (o_l, o_m)))
            s1, st1, thrust, sf = physics(s, st, loss, cmd, wn, we, wd, dt)
            a[:13], a[o_r:o_l], a[o_f:o_t], a[o_t] = s1, st1, sf, thrust
            if take and not (ground and s1[2] > 0.0):
                gx, gy, gz, ax, ay, az = a[o_m:o_f].tolist()
                a[o_m:o_f] = (gx + s1[10], gy + s1[11], gz + s1[12], ax + sf[0], ay + sf[1], az + sf[2])
            return s1[2]

        sim._physics_arena = physics_then_raw
    sensors = [sid for sid in SensorId if sim.sensor_period_us(sid)]
    pollers = {sid: sim.healthy_poller(sid) for sid in sensors}
    h = p.hover_thrust_per_rotor_n
    log: list = []
    for k in range(2500):
        t = sim.t_us
        if k == 700:
            sim.add_fault(SensorStuck(sensor=SensorId.MAG, start_us=800_000, end_us=900_000))
            sim.add_fault(SensorDelayed(sensor=SensorId.POSITION, start_us=700_000, end_us=1_000_000,
                                        extra_latency_us=30_000))
            sim.add_fault(SensorBiasStep(sensor=SensorId.IMU, start_us=1_200_000, bias=(0.01, 0.0, 0.0)))
        if k == 1500:
            sim.clear_sensor_faults(SensorId.POSITION)
        for sid in sensors:
            if t % sim.sensor_period_us(sid) == 0:
                if bound:
                    log.append(pollers[sid](t))
                else:
                    sample = sim.poll(sid, t)
                    log.append(None if sample is not None and sim.sensor_unhealthy(sid) else sample)
        T = (1.15 * h, 1.1 * h, 1.12 * h, 1.1 * h) if k < 800 else (0.3 * h,) * 4
        sim.step_thrusts(t, T)
        if k % 10 == 0:
            log.append(sim.truth)
    log.extend(sim.drain_events())
    return log


@pytest.mark.parametrize("source", [FixKind.GPS, FixKind.MOCAP])
def test_bound_pollers_and_the_folded_imu_sample_fly_the_same_bits(source: FixKind) -> None:
    # The runtime's bound pollers (a shortcut while a sensor is plain, poll's path once it has
    # faults) against poll plus the health check; the physics kernel's raw IMU sample against
    # the one taken in Python after the step: every sample, truth and event the same (==),
    # through a take-off, faults added and cleared, and a touchdown.
    ref = _fly_polled(False, source, split_physics=True)
    assert _fly_polled(True, source) == ref
    assert _fly_polled(False, source) == ref
    kinds = {e.kind.value for e in ref if hasattr(e, "kind") and hasattr(e, "impact_speed_m_s")}
    assert {"liftoff", "touchdown"} <= kinds
    assert sum(x is None for x in ref) > 0  # some samples withheld (the dropout, the stuck mag)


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
