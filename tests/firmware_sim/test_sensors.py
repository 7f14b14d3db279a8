"""Sensor bus: noise statistics against the configured densities, rates, latency, dropouts, faults."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from firmware_sim.bus import ActuatorCommand, FixKind, SensorBiasStep, SensorDropout, SensorId, SensorStuck
from firmware_sim.profile import load_vehicle_profile
from firmware_sim.simulator import Simulator


def with_sensors(profile, **changes):
    """A copy of ``profile`` with ``sensors.<name>`` fields replaced: imu={...}, gps={...}."""
    s = profile.sensors
    new = {k: dataclasses.replace(getattr(s, k), **v) for k, v in changes.items()}
    return dataclasses.replace(profile, sensors=dataclasses.replace(s, **new))


def poll_many(sim: Simulator, sid: SensorId, n: int, t0_us: int = 0) -> list:
    """Poll ``n`` scheduled instants while the vehicle rests (state constant)."""
    period = sim.sensor_period_us(sid)
    out = []
    for k in range(n):
        s = sim.poll(sid, t0_us + k * period)
        if s is not None:
            out.append(s)
    return out


def test_imu_white_noise_matches_noise_density() -> None:
    p = with_sensors(load_vehicle_profile("iris"),
                     imu={"gyro_bias_random_walk_rad_s2_rthz": 0.0, "accel_bias_random_walk_m_s3_rthz": 0.0,
                          "gyro_noise_density_rad_s_rthz": 0.004, "accel_noise_density_m_s2_rthz": 0.03,
                          "rate_hz": 250.0})
    sim = Simulator(p, seed=11)
    samples = poll_many(sim, SensorId.IMU, 20_000)
    gyro = np.array([s.gyro_frd_rad_s for s in samples])
    accel = np.array([s.accel_frd_m_s2 for s in samples])
    assert sim.sensor_period_us(SensorId.IMU) == 4000
    np.testing.assert_allclose(gyro.std(axis=0), 0.004 * math.sqrt(250.0), rtol=0.1)
    np.testing.assert_allclose(accel.std(axis=0), 0.03 * math.sqrt(250.0), rtol=0.1)
    np.testing.assert_allclose(gyro.mean(axis=0), 0.0, atol=3 * 0.08 / math.sqrt(20_000))
    np.testing.assert_allclose(accel.mean(axis=0), (0.0, 0.0, -p.gravity_m_s2), atol=0.02)


def test_imu_bias_random_walk_matches_its_density() -> None:
    p = with_sensors(load_vehicle_profile("iris"),
                     imu={"gyro_noise_density_rad_s_rthz": 0.0, "accel_noise_density_m_s2_rthz": 0.0,
                          "gyro_bias_random_walk_rad_s2_rthz": 0.001, "accel_bias_random_walk_m_s3_rthz": 0.02})
    sim = Simulator(p, seed=5)
    samples = poll_many(sim, SensorId.IMU, 20_000)
    dg = np.diff(np.array([s.gyro_frd_rad_s for s in samples]), axis=0)
    da = np.diff(np.array([s.accel_frd_m_s2 for s in samples]), axis=0)
    dt = 1.0 / p.sensors.imu.output_rate_hz  # the walk steps once per delivered sample
    assert sim.sensor_period_us(SensorId.IMU) == round(dt * 1e6)
    np.testing.assert_allclose(dg.std(axis=0), 0.001 * math.sqrt(dt), rtol=0.1)
    np.testing.assert_allclose(da.std(axis=0), 0.02 * math.sqrt(dt), rtol=0.1)


def test_integrating_imu_delivers_the_mean_of_its_raw_samples_with_the_noise_of_that_mean() -> None:
    # Raw 1 kHz, delivered at 250 Hz; the simulator hands each physics step's end state to
    # the IMU. Resting on the ground the truth is constant, so the spread is the noise alone.
    p = with_sensors(load_vehicle_profile("iris"),
                     imu={"gyro_bias_random_walk_rad_s2_rthz": 0.0, "accel_bias_random_walk_m_s3_rthz": 0.0,
                          "gyro_noise_density_rad_s_rthz": 0.004, "accel_noise_density_m_s2_rthz": 0.03,
                          "rate_hz": 1000.0, "output_rate_hz": 250.0})
    sim = Simulator(p, seed=12)
    idle = ActuatorCommand(t_us=0, rotor_thrust_n=(0.0,) * 4)
    period = sim.sensor_period_us(SensorId.IMU)
    assert period == 4000
    samples = []
    for k in range(20_000 * 4):
        t = k * 1000
        if t % period == 0:
            samples.append(sim.poll(SensorId.IMU, t))
        sim.step_physics(t, idle)
    assert samples[0].samples_averaged == 1  # nothing before t = 0
    assert {s.samples_averaged for s in samples[1:]} == {4}
    gyro = np.array([s.gyro_frd_rad_s for s in samples])
    accel = np.array([s.accel_frd_m_s2 for s in samples])
    np.testing.assert_allclose(gyro.std(axis=0), 0.004 * math.sqrt(250.0), rtol=0.1)
    np.testing.assert_allclose(accel.std(axis=0), 0.03 * math.sqrt(250.0), rtol=0.1)
    np.testing.assert_allclose(accel.mean(axis=0), (0.0, 0.0, -p.gravity_m_s2), atol=0.02)


def test_integrating_imu_sample_is_the_mean_of_the_truth_at_its_raw_instants() -> None:
    # Noise off, a tumbling vehicle in the air: each delivered sample must be the mean of the
    # true rate and specific force at the four raw instants t − 3 ms … t.
    p = with_sensors(load_vehicle_profile("iris"),
                     imu={"gyro_bias_random_walk_rad_s2_rthz": 0.0, "accel_bias_random_walk_m_s3_rthz": 0.0,
                          "gyro_noise_density_rad_s_rthz": 0.0, "accel_noise_density_m_s2_rthz": 0.0,
                          "rate_hz": 1000.0, "output_rate_hz": 250.0})
    sim = Simulator(p, seed=1, initial_pos_ned_m=(0.0, 0.0, -50.0), initial_rate_frd_rad_s=(1.0, -2.0, 0.5))
    cmd = ActuatorCommand(t_us=0, rotor_thrust_n=(9.0, 2.0, 5.0, 3.0))
    truth = []
    checked = 0
    for k in range(400):
        t = k * 1000
        truth.append(sim.truth)
        if t % 4000 == 0:
            s = sim.poll(SensorId.IMU, t)
            raw = truth[-4:] if k else truth[-1:]
            assert s.samples_averaged == len(raw)
            np.testing.assert_allclose(s.gyro_frd_rad_s, np.mean([r.rate_frd_rad_s for r in raw], axis=0),
                                       rtol=0, atol=1e-12)
            np.testing.assert_allclose(s.accel_frd_m_s2,
                                       np.mean([r.specific_force_frd_m_s2 for r in raw], axis=0),
                                       rtol=0, atol=1e-12)
            checked += 1
        sim.step_physics(t, cmd)
    assert checked == 100
    # and the mean differs from the instantaneous value here (the check is not vacuous)
    assert abs(s.gyro_frd_rad_s[2] - truth[-1].rate_frd_rad_s[2]) > 1e-4


def test_imu_output_rate_must_divide_its_sampling_rate() -> None:
    import yaml

    from firmware_sim.profile import builtin_profile_path, vehicle_profile_from_mapping
    from qsconfig import SchemaError

    raw = yaml.safe_load(builtin_profile_path("iris").read_text())
    raw["vehicle"]["sensors"]["imu"]["output_rate_hz"] = 300.0
    with pytest.raises(SchemaError) as info:
        vehicle_profile_from_mapping(raw["vehicle"])
    assert info.value.key_path == "vehicle.sensors.imu"
    assert "output_rate_hz (300) must divide rate_hz (1000)" in info.value.reason


@pytest.mark.parametrize("source", [FixKind.GPS, FixKind.MOCAP])
def test_position_fix_noise_rate_and_latency(source: FixKind) -> None:
    p = load_vehicle_profile("iris")
    cfg = p.sensors.position(source)
    sim = Simulator(p, seed=3, position_source=source)
    period = sim.sensor_period_us(SensorId.POSITION)
    assert period == round(1e6 / cfg.rate_hz)
    latency_us = round(cfg.latency_s * 1e6)
    samples = []
    for k in range(4000):
        t = k * period
        s = sim.poll(SensorId.POSITION, t)
        if s is not None:
            assert s.t_us == t - latency_us  # delivered exactly one latency after measuring
            assert s.kind is source
            samples.append(s)
    assert len(samples) == 4000 - latency_us // period
    pos = np.array([s.pos_ned_m for s in samples])
    np.testing.assert_allclose(pos.std(axis=0), (cfg.pos_noise_std_m, cfg.pos_noise_std_m, cfg.vertical_std_m),
                               rtol=0.1)
    if cfg.has_velocity:
        vel = np.array([s.vel_ned_m_s for s in samples])
        np.testing.assert_allclose(vel.std(axis=0), cfg.vel_noise_std_m_s, rtol=0.1)
    else:
        assert all(s.vel_ned_m_s is None for s in samples)


def test_random_dropouts_happen_at_the_configured_rate() -> None:
    p = with_sensors(load_vehicle_profile("iris"), gps={"dropout_probability": 0.2, "latency_s": 0.0})
    sim = Simulator(p, seed=9)
    got = poll_many(sim, SensorId.POSITION, 10_000)
    assert len(got) / 10_000 == pytest.approx(0.8, abs=0.02)


def test_baro_and_mag_noise() -> None:
    p = load_vehicle_profile("iris")
    sim = Simulator(p, seed=4, initial_yaw_rad=0.5)
    baro = poll_many(sim, SensorId.BARO, 5000)
    alt = np.array([b.alt_m for b in baro])
    assert alt.std() == pytest.approx(p.sensors.baro.alt_noise_std_m, rel=0.1)
    assert abs(alt.mean()) < 0.01
    # pressure follows the ISA altitude the sensor reports
    b = baro[0]
    assert b.pressure_pa == pytest.approx(101325.0 * (1 - 2.25577e-5 * b.alt_m) ** 5.25588)
    mag = poll_many(sim, SensorId.MAG, 5000)
    hd = np.array([m.heading_rad for m in mag])
    assert hd.mean() == pytest.approx(0.5, abs=1e-3)
    assert hd.std() == pytest.approx(p.sensors.mag.heading_noise_std_rad, rel=0.1)
    field = np.array([m.field_frd_gauss for m in mag])
    bn, be, bd = p.sensors.mag.earth_field_ned_gauss
    c, s = math.cos(0.5), math.sin(0.5)
    np.testing.assert_allclose(field.mean(axis=0), (c * bn + s * be, -s * bn + c * be, bd), atol=3e-4)
    assert field.std(axis=0) == pytest.approx([p.sensors.mag.field_noise_std_gauss] * 3, rel=0.1)


def test_sensors_follow_a_moving_vehicle() -> None:
    # climbing: the baro altitude rises with −z and the GPS follows the position
    p = with_sensors(load_vehicle_profile("iris"), gps={"latency_s": 0.0})
    sim = Simulator(p, seed=1)
    T = (1.3 * p.hover_thrust_per_rotor_n,) * 4
    last = {}
    for _ in range(2000):
        t = sim.t_us
        for sid in (SensorId.BARO, SensorId.POSITION):
            if t % sim.sensor_period_us(sid) == 0:
                s = sim.poll(sid, t)
                if s is not None:
                    last[sid] = (s, sim.truth)
        sim.step_physics(t, ActuatorCommand(t_us=t, rotor_thrust_n=T))
    baro, truth = last[SensorId.BARO]
    assert baro.alt_m == pytest.approx(-truth.pos_ned_m[2], abs=0.5)
    fix, truth = last[SensorId.POSITION]
    assert fix.pos_ned_m[2] == pytest.approx(truth.pos_ned_m[2], abs=4 * 0.8)
    assert truth.pos_ned_m[2] < -1.0


def test_dropout_fault_silences_the_sensor_and_marks_it_unhealthy() -> None:
    p = load_vehicle_profile("iris")
    sim = Simulator(p, faults=(SensorDropout(sensor=SensorId.MAG, start_us=100_000, end_us=200_000),))
    period = sim.sensor_period_us(SensorId.MAG)
    got = [sim.poll(SensorId.MAG, k * period) for k in range(30)]
    assert all(g is None for g in got[10:20]) and all(g is not None for g in got[:10] + got[20:])
    assert SensorId.MAG in sim.sensor_status.healthy  # sim.t_us = 0: before the window
    for k in range(150):
        sim.step_physics(k * 1000, ActuatorCommand(t_us=k * 1000, rotor_thrust_n=(0.0,) * 4))
    st = sim.sensor_status
    assert SensorId.MAG in st.present and SensorId.MAG not in st.healthy
    assert SensorId.IMU in st.healthy


def test_stuck_fault_repeats_the_last_good_values() -> None:
    p = load_vehicle_profile("iris")
    period = round(1e6 / p.sensors.imu.output_rate_hz)
    sim = Simulator(p, faults=(SensorStuck(sensor=SensorId.IMU, start_us=5 * period - 1),))
    got = poll_many(sim, SensorId.IMU, 20)
    assert len({g.gyro_frd_rad_s for g in got[:5]}) == 5  # noisy while healthy
    assert all(g.gyro_frd_rad_s == got[4].gyro_frd_rad_s for g in got[5:])
    assert [g.t_us for g in got] == [k * period for k in range(20)]


def test_bias_step_shifts_the_output_by_the_bias() -> None:
    p = load_vehicle_profile("iris")
    bias = (0.0, 0.0, 3.0)
    faulty = Simulator(p, seed=2, faults=(SensorBiasStep(sensor=SensorId.POSITION, start_us=500_000, bias=bias),))
    clean = Simulator(p, seed=2)
    a = poll_many(faulty, SensorId.POSITION, 20)
    b = poll_many(clean, SensorId.POSITION, 20)
    for sa, sb in zip(a, b):
        shift = 3.0 if sa.t_us >= 500_000 else 0.0
        assert sa.pos_ned_m[2] - sb.pos_ned_m[2] == pytest.approx(shift, abs=1e-12)
    assert SensorId.POSITION in faulty.sensor_status.healthy  # a bias is not self-detected


def test_disabled_sensor_is_absent() -> None:
    p = with_sensors(load_vehicle_profile("iris"), mag={"enabled": False})
    sim = Simulator(p)
    assert sim.poll(SensorId.MAG, 0) is None
    assert sim.sensor_period_us(SensorId.MAG) == 0  # nothing to schedule
    assert SensorId.MAG not in sim.sensor_status.present


def test_rate_that_misses_the_physics_grid_is_refused() -> None:
    p = with_sensors(load_vehicle_profile("iris"), imu={"rate_hz": 400.0, "output_rate_hz": None})
    with pytest.raises(ValueError, match="imu: rate 400 Hz"):
        Simulator(p)


def test_samples_built_through_the_slots_equal_the_dataclass_constructor(monkeypatch) -> None:
    # Given a flight of every sensor (GPS with velocity), once with the sample builders the
    # bus uses (``qsconfig.positional`` builders: through the slots) and once through the
    # dataclasses' own constructors, from the same seed, the vehicle climbing and turning
    from firmware_sim import bus, sensors

    def flown() -> list:
        sim = Simulator(load_vehicle_profile("iris"), seed=5, position_source=FixKind.GPS)
        hover = sim.profile.mass_kg * 9.80665 / len(sim.profile.rotors)
        out = []
        for k in range(3000):  # 3 s
            t = sim.t_us
            for sid in SensorId:
                period = sim.sensor_period_us(sid)
                if period and t % period == 0:
                    s = sim.poll(sid, t)
                    if s is not None:
                        out.append(s)
            thrusts = tuple(hover * (1.2 + 0.05 * ((i + k // 500) % 2)) for i in range(len(sim.profile.rotors)))
            sim.step_thrusts(t, thrusts)
        return out

    fast = flown()

    def through_init(cls):
        return lambda *values: cls(**dict(zip((f.name for f in dataclasses.fields(cls)), values)))

    for name, cls in (("_imu_sample", bus.ImuSample), ("_fix_sample", bus.PositionFixSample),
                      ("_baro_sample_of", bus.BaroSample), ("_mag_sample", bus.MagSample)):
        monkeypatch.setattr(sensors, name, through_init(cls))
    slow = flown()
    # Then both flights delivered the same samples, of the same types, field for field
    assert len(fast) > 1000 and {type(s) for s in fast} == {bus.ImuSample, bus.PositionFixSample,
                                                             bus.BaroSample, bus.MagSample}
    assert fast == slow and [repr(s) for s in fast] == [repr(s) for s in slow]
    # and a sample built through the slots is as frozen as any
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast[0].t_us = 0
