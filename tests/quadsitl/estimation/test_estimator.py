"""Estimator: converges to analytic truth on synthetic sensor streams; robust to bad timing."""

from __future__ import annotations

import importlib.util
import math
import sys
from pathlib import Path

import pytest

from firmware_sim.bus import FixKind, ImuSample, MagSample, PositionFixSample
from firmware_sim.rotations import quat_from_euler, quat_to_euler
from qsconfig import SchemaError, from_mapping
from quadsitl.estimation.estimator import Estimator, EstimatorConfig


def _load_synthetic():
    name = "quadsitl_tests_estimation_synthetic"
    if name in sys.modules:
        return sys.modules[name]
    spec = importlib.util.spec_from_file_location(name, Path(__file__).with_name("synthetic.py"))
    mod = importlib.util.module_from_spec(spec)
    sys.modules[name] = mod
    spec.loader.exec_module(mod)
    return mod


syn = _load_synthetic()
CFG = EstimatorConfig(gravity_m_s2=syn.G)


def _finite(est) -> bool:
    vals = (*est.pos_ned_m, *est.vel_ned_m_s, *est.q_ned_frd, *est.rate_frd_rad_s, est.yaw_rad,
            *est.pos_meas_ned_m, est.heading_meas_rad)
    return all(math.isfinite(v) for v in vals)


def _pos_err(est, tr) -> float:
    return math.dist(est.pos_ned_m, tr.pos)


def test_estimate_before_any_sample_is_finite_and_invalid() -> None:
    est = Estimator(CFG, (1.0, 2.0, -0.5), 0.7)
    e = est.estimate(0)
    assert _finite(e) and not e.attitude_valid and not e.position_valid
    assert e.pos_ned_m == (1.0, 2.0, -0.5) and e.yaw_rad == pytest.approx(0.7)


def test_constant_attitude_converges_from_a_wrong_start() -> None:
    # Given a vehicle held still at roll 8.6°, pitch −5.7°, yaw 46°, away from its start guess
    q = quat_from_euler(0.15, -0.1, 0.8)
    truth = syn.constant_attitude(q, pos=(1.0, -2.0, -3.0))
    est = Estimator(CFG, (0.0, 0.0, 0.0), 0.0)
    st = syn.Streams(gyro_noise=0.003, accel_noise=0.03, mag_noise=0.01)
    syn.run(est, truth, 10.0, st)
    e = est.estimate(10_000_000)
    # Then attitude and position converge to the truth
    assert syn.att_error_rad(e.q_ned_frd, q) < math.radians(0.5)
    assert _pos_err(e, truth(10.0)) < 0.01
    assert math.hypot(*e.vel_ned_m_s) < 0.05
    assert e.attitude_valid and e.position_valid and _finite(e)


def test_rotation_at_constant_rate_is_tracked() -> None:
    # Given a constant body rate about a skew axis, with noise
    rate = (0.3, -0.2, 0.5)
    truth = syn.constant_rate((1.0, 0.0, 0.0, 0.0), rate)
    est = Estimator(CFG)
    worst = [0.0]

    def check(t_us: int) -> None:
        if t_us >= 2_000_000 and t_us % 10_000 == 0:
            e = est.estimate(t_us)
            worst[0] = max(worst[0], syn.att_error_rad(e.q_ned_frd, truth(t_us * 1e-6).q))
            assert e.rate_frd_rad_s == pytest.approx(rate, abs=0.02)

    syn.run(est, truth, 12.0, syn.Streams(gyro_noise=0.003, accel_noise=0.03), on_step=check)
    # Then the attitude error stays under a degree over ten seconds of rotation
    assert worst[0] < math.radians(1.0)


def test_constant_acceleration_is_tracked_without_tilting_the_estimate() -> None:
    # Given a level vehicle accelerating at 1.2 m/s² (a complementary filter that trusts the
    # accelerometer as gravity would tilt ~7°), mocap at 100 Hz with 20 ms latency
    q = quat_from_euler(0.0, 0.0, 0.3)
    truth = syn.constant_acceleration(q, (1.0, -0.5, -0.4))
    est = Estimator(CFG)
    st = syn.Streams(fix_latency_us=20_000, accel_noise=0.03, gyro_noise=0.002)
    worst_tilt = [0.0]

    def check(t_us: int) -> None:
        if t_us >= 3_000_000 and t_us % 10_000 == 0:
            e = est.estimate(t_us)
            worst_tilt[0] = max(worst_tilt[0], syn.att_error_rad(e.q_ned_frd, q))

    syn.run(est, truth, 8.0, st, on_step=check)
    e = est.estimate(8_000_000)
    tr = truth(8.0)
    # Then position (32 m travelled) and velocity match, and the attitude stays level
    assert _pos_err(e, tr) < 0.02
    assert math.dist(e.vel_ned_m_s, tr.vel) < 0.05
    assert worst_tilt[0] < math.radians(1.0)


def test_gyro_bias_is_estimated() -> None:
    bias = (0.02, -0.015, 0.01)
    q = quat_from_euler(0.1, 0.05, -1.0)
    # (faster bias gains than the defaults, which are tuned for the Iris's tiny gyro bias)
    est = Estimator(EstimatorConfig(gravity_m_s2=syn.G, att_ki=0.05, mag_ki=0.05), (0.0, 0.0, 0.0), -1.0)
    syn.run(est, syn.constant_attitude(q), 60.0, syn.Streams(gyro_bias=bias, gyro_noise=0.002))
    assert est.gyro_bias_frd_rad_s == pytest.approx(bias, abs=0.002)
    e = est.estimate(60_000_000)
    assert e.rate_frd_rad_s == pytest.approx((0.0, 0.0, 0.0), abs=0.005)
    assert syn.att_error_rad(e.q_ned_frd, q) < math.radians(0.5)


def test_vertical_accelerometer_bias_is_estimated_and_does_not_bias_position() -> None:
    est = Estimator(CFG)
    q = quat_from_euler(0.0, 0.0, 0.0)
    syn.run(est, syn.constant_attitude(q, pos=(0.0, 0.0, -2.0)), 40.0,
            syn.Streams(accel_bias=(0.0, 0.0, 0.3), fix_std=0.01))
    assert est.accel_bias_ned_m_s2[2] == pytest.approx(0.3, abs=0.03)
    e = est.estimate(40_000_000)
    assert abs(e.pos_ned_m[2] + 2.0) < 0.01 and abs(e.vel_ned_m_s[2]) < 0.05


def test_gps_latency_is_compensated() -> None:
    # Given GPS at 10 Hz, 150 ms late, on a vehicle cruising at 3 m/s
    q = quat_from_euler(0.0, 0.0, 0.0)
    truth = syn.constant_acceleration(q, (0.0, 0.0, 0.0), vel0=(3.0, 1.0, 0.0))
    est = Estimator(CFG)
    st = syn.Streams(fix_period_us=100_000, fix_latency_us=150_000, fix_kind=FixKind.GPS,
                     fix_std=0.02, vel_std=0.05, accel_noise=0.02)
    errs = []
    syn.run(est, truth, 10.0, st,
            on_step=lambda t: errs.append(_pos_err(est.estimate(t), truth(t * 1e-6))) if t > 3e6 else None)
    # Then the estimate is where the vehicle is now, not where it was 150 ms ago (0.47 m)
    assert max(errs) < 0.05


def test_baro_alone_holds_altitude() -> None:
    est = Estimator(CFG, (0.0, 0.0, -5.0))
    truth = syn.constant_attitude((1.0, 0.0, 0.0, 0.0), pos=(0.0, 0.0, -5.0))
    st = syn.Streams(fix_period_us=None, baro_period_us=20_000, baro_std=0.3,
                     accel_bias=(0.0, 0.0, 0.2), accel_noise=0.05)
    syn.run(est, truth, 30.0, st)
    e = est.estimate(30_000_000)
    assert abs(e.pos_ned_m[2] + 5.0) < 0.3 and not e.position_valid


def test_dt_comes_from_the_sample_timestamps_and_is_clamped() -> None:
    est = Estimator(CFG)
    rz = 0.5
    f = (0.0, 0.0, -syn.G)
    t = 0
    # Irregular spacing: the integrated yaw follows the timestamps exactly
    for i in range(2001):
        est.on_imu(ImuSample(t_us=t, accel_frd_m_s2=f, gyro_frd_rad_s=(0.0, 0.0, rz)))
        t += 500 if i % 2 else 1500
    t_last = t - (500 if 2000 % 2 else 1500)
    assert est.estimate(t_last).yaw_rad == pytest.approx(rz * t_last * 1e-6, abs=1e-6)
    yaw0 = est.estimate(t_last).yaw_rad
    # Duplicates and samples from the past are ignored
    est.on_imu(ImuSample(t_us=t_last, accel_frd_m_s2=f, gyro_frd_rad_s=(0.0, 0.0, 50.0)))
    est.on_imu(ImuSample(t_us=t_last - 5000, accel_frd_m_s2=f, gyro_frd_rad_s=(0.0, 0.0, 50.0)))
    assert est.estimate(t_last).yaw_rad == yaw0
    # A 300 ms gap is integrated as imu_dt_max_s, not as 300 ms
    est.on_imu(ImuSample(t_us=t_last + 300_000, accel_frd_m_s2=f, gyro_frd_rad_s=(0.0, 0.0, rz)))
    assert est.estimate(t_last + 300_000).yaw_rad == pytest.approx(yaw0 + rz * CFG.imu_dt_max_s, abs=1e-6)


def test_dropouts_coast_and_never_nan() -> None:
    q = quat_from_euler(0.05, 0.0, 0.2)
    truth = syn.constant_attitude(q, pos=(0.0, 0.0, -2.0))
    est = Estimator(CFG, (0.0, 0.0, -2.0), 0.2)
    seen = {"att_invalid": False, "pos_invalid": False}

    def check(t_us: int) -> None:
        if t_us % 4000 == 0:
            e = est.estimate(t_us)
            assert _finite(e)
            if 2_500_000 <= t_us < 3_000_000:
                seen["att_invalid"] |= not e.attitude_valid
            if 7_500_000 <= t_us < 9_000_000:
                seen["pos_invalid"] |= not e.position_valid

    syn.run(est, truth, 12.0, syn.Streams(accel_noise=0.05, gyro_noise=0.003), on_step=check,
            imu_dropout=(2_000_000, 3_000_000), fix_dropout=(6_000_000, 9_000_000))
    assert seen["att_invalid"] and seen["pos_invalid"]
    e = est.estimate(12_000_000)
    assert e.attitude_valid and e.position_valid
    assert _pos_err(e, truth(12.0)) < 0.01


def test_non_finite_samples_are_refused() -> None:
    est = Estimator(CFG)
    est.on_imu(ImuSample(t_us=0, accel_frd_m_s2=(0.0, 0.0, -syn.G), gyro_frd_rad_s=(0.0, 0.0, 0.0)))
    est.on_imu(ImuSample(t_us=1000, accel_frd_m_s2=(math.nan, 0.0, -syn.G), gyro_frd_rad_s=(0.0, 0.0, 0.0)))
    est.on_imu(ImuSample(t_us=2000, accel_frd_m_s2=(0.0, 0.0, -syn.G), gyro_frd_rad_s=(math.inf, 0.0, 0.0)))
    est.on_position(PositionFixSample(t_us=2000, kind=FixKind.MOCAP, pos_ned_m=(math.nan, 0.0, 0.0),
                                      vel_ned_m_s=None, pos_std_m=0.01, vel_std_m_s=0.1))
    est.on_position(PositionFixSample(t_us=2000, kind=FixKind.MOCAP, pos_ned_m=(0.0, 0.0, 0.0),
                                      vel_ned_m_s=None, pos_std_m=-1.0, vel_std_m_s=0.1))
    est.on_mag(MagSample(t_us=2000, heading_rad=math.nan, field_frd_gauss=(0.0, 0.0, 0.0)))
    assert est.n_refused == 5
    assert _finite(est.estimate(3000))


def test_a_source_claiming_to_be_exact_is_fused_not_refused() -> None:
    # A noise-free simulated fix claims sigma = 0; the filter floors the claim and follows it.
    est = Estimator(CFG)
    syn.run(est, syn.constant_attitude((1.0, 0.0, 0.0, 0.0)), 1.0, syn.Streams())
    for k in range(50):
        est.on_position(PositionFixSample(t_us=1_000_000 + 10_000 * k, kind=FixKind.MOCAP,
                                          pos_ned_m=(0.0, 0.0, 0.0), vel_ned_m_s=None,
                                          pos_std_m=0.0, vel_std_m_s=0.0))
    assert est.n_refused == 0
    assert _finite(est.estimate(1_500_000))


def test_position_fix_far_off_is_gated_then_accepted_if_it_persists() -> None:
    est = Estimator(CFG)
    truth = syn.constant_attitude((1.0, 0.0, 0.0, 0.0))
    syn.run(est, truth, 2.0, syn.Streams())
    # A single wild fix is rejected...
    est.on_position(PositionFixSample(t_us=2_000_000, kind=FixKind.MOCAP, pos_ned_m=(5.0, 0.0, 0.0),
                                      vel_ned_m_s=None, pos_std_m=0.002, vel_std_m_s=0.1))
    assert abs(est.estimate(2_000_000).pos_ned_m[0]) < 0.01 and est.n_gated >= 1
    # ... but the vehicle really was moved: after repeated agreement the filter resets to it
    moved = syn.constant_attitude((1.0, 0.0, 0.0, 0.0), pos=(5.0, 0.0, 0.0))
    syn.run(est, moved, 3.0, syn.Streams(), t0_us=2_001_000)
    assert est.estimate(3_000_000).pos_ned_m[0] == pytest.approx(5.0, abs=0.01)


def test_config_loads_through_the_schema_with_key_path_errors() -> None:
    cfg = from_mapping(EstimatorConfig, {"att_kp": 0.8, "use_baro": False}, "estimator")
    assert cfg.att_kp == 0.8 and not cfg.use_baro
    with pytest.raises(SchemaError, match="estimator: baro_std_m: must be > 0"):
        from_mapping(EstimatorConfig, {"baro_std_m": -1.0}, "estimator")
    with pytest.raises(SchemaError, match=r"estimator\.att_kpp"):
        from_mapping(EstimatorConfig, {"att_kpp": 1.0}, "estimator")


def test_mag_heading_corrects_yaw() -> None:
    q = quat_from_euler(0.0, 0.0, 2.5)
    est = Estimator(CFG, (0.0, 0.0, 0.0), 0.0)
    syn.run(est, syn.constant_attitude(q), 5.0, syn.Streams(mag_latency_us=10_000))
    assert quat_to_euler(est.estimate(5_000_000).q_ned_frd)[2] == pytest.approx(2.5, abs=0.01)
    assert est.estimate(5_000_000).heading_meas_rad == pytest.approx(2.5, abs=1e-9)


def test_first_fix_is_fused_not_jumped_to() -> None:
    # The vehicle starts where it was told (home); a first GPS fix 0.6 m off (noise) moves the
    # estimate by the Kalman share, not all the way.
    est = Estimator(CFG)
    syn.run(est, syn.constant_attitude((1.0, 0.0, 0.0, 0.0)), 0.5, syn.Streams(fix_period_us=None))
    est.on_position(PositionFixSample(t_us=500_000, kind=FixKind.GPS, pos_ned_m=(0.6, 0.0, 0.0),
                                      vel_ned_m_s=(0.0, 0.0, 0.0), pos_std_m=0.5, vel_std_m_s=0.1))
    x = est.estimate(500_000).pos_ned_m[0]
    assert 0.0 < x < 0.1 and est.n_resets == 0



def test_batched_imu_propagation_matches_per_sample_propagation() -> None:
    # Given a tumbling vehicle (0.8 rad/s about a skew axis) with late GPS, late mag and baro:
    # the filter propagated over 4 ms of accumulated IMU samples (the default) and the same
    # filter propagated on every sample (imu_batch_s = 0) must publish the same estimate.
    truth = syn.constant_rate(quat_from_euler(0.1, -0.05, 0.3), (0.4, -0.3, 0.6))
    st = syn.Streams(fix_period_us=100_000, fix_latency_us=150_000, fix_kind=FixKind.GPS,
                     fix_std=0.02, vel_std=0.05, accel_noise=0.03, gyro_noise=0.003,
                     mag_latency_us=10_000, baro_period_us=20_000, baro_std=0.3)

    def fly(batch_s: float) -> list:
        est = Estimator(EstimatorConfig(gravity_m_s2=syn.G, imu_batch_s=batch_s))
        out = []
        syn.run(est, truth, 6.0, st,
                on_step=lambda t: out.append(est.estimate(t)) if t % 4000 == 0 else None)
        return out

    per_sample, batched = fly(0.0), fly(0.004)
    assert len(per_sample) == len(batched) == 1501
    for a, b in zip(per_sample, batched):
        assert math.dist(a.pos_ned_m, b.pos_ned_m) < 2e-4
        assert math.dist(a.vel_ned_m_s, b.vel_ned_m_s) < 1e-3
        assert syn.att_error_rad(a.q_ned_frd, b.q_ned_frd) < math.radians(0.01)
        assert math.dist(a.rate_frd_rad_s, b.rate_frd_rad_s) < 1e-4


def test_a_tilt_error_at_rest_is_levelled_out_by_the_still_gps_fix() -> None:
    # Given a level vehicle at rest on GPS (velocity 0 in every fix), long after the alignment
    # window, whose attitude estimate is knocked 15° off (as a touchdown that the simulator
    # levels without the gyro seeing the rotation does: envelope row 888, a PID hop in wind;
    # an error under 10° is left to the flight's own correction)
    q = quat_from_euler(0.0, 0.0, 0.4)
    truth = syn.constant_attitude(q)
    est = Estimator(CFG, (0.0, 0.0, 0.0), 0.4)
    st = syn.Streams(fix_kind=FixKind.GPS, fix_period_us=100_000, fix_std=0.3, vel_std=0.1,
                     accel_noise=0.03, gyro_noise=0.002)
    syn.run(est, truth, 3.0, st)
    est.att.w, est.att.x, est.att.y, est.att.z = quat_from_euler(math.radians(12.0), math.radians(-9.0), 0.4)
    syn.run(est, truth, 4.0, st, t0_us=3_001_000)
    # Then the still fixes let the accelerometer re-level it at the alignment gain within 1 s
    # (flown: 0.80°; at the flight gain, against an a_kin the tilt's own velocity drift drags
    # along, it was still 11.8° off)
    assert syn.att_error_rad(est.estimate(4_000_000).q_ned_frd, q) < math.radians(1.5)
