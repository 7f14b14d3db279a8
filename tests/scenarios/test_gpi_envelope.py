"""GPI at the corners of the flight envelope (../shared/ENVELOPE.md), flown with its defaults.

Each flight is a scenario file written here from the documented format, the way a user
would write it; each asserts no crash and an RMS bound within ~3x of what it flies (the
measured value is in the comment, `quadsitl fly` on the same file and seed).
"""

from __future__ import annotations

import math
from pathlib import Path

import pytest
import yaml

from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

MOCAP = {"position_source": "mocap"}
CLEAN_MOCAP = {
    "position_source": "mocap",
    "imu": {"gyro_noise_density_rad_s_rthz": 0.0, "gyro_bias_random_walk_rad_s2_rthz": 0.0,
            "accel_noise_density_m_s2_rthz": 0.0, "accel_bias_random_walk_m_s3_rthz": 0.0},
    "mocap": {"pos_noise_std_m": 1.0e-6},
    "baro": {"alt_noise_std_m": 1.0e-6},
    "mag": {"heading_noise_std_rad": 1.0e-6, "field_noise_std_gauss": 1.0e-6},
}
FIGURE8 = {"kind": "figure8", "center_ned_m": [0.0, 0.0, -2.0], "half_length_m": 3.0, "width_m": 3.0,
           "omega_rad_s": 0.5, "yaw": 0.0}
# 2 m radius at 1.68 rad/s: 3.36 m/s, v²/r = 5.65 m/s² = g·tan 30°
CIRCLE_30DEG = {"kind": "circle", "center_ned_m": [0.0, 0.0, -2.0], "radius_m": 2.0, "omega_rad_s": 1.68,
                "ramp_s": 3.0, "yaw": 0.0}
ENTRY = [5.0 * math.cos(5.22), 5.0 * math.sin(5.22), -2.0]  # on the circle below, at its phase 5.22


def _sampled_on_gps(rotors_s: tuple[float, float], imu: tuple[float, float, float, float], baro_m: float,
                    mag: tuple[float, float], gps: tuple[float, float, float]) -> dict:
    """``vehicle_overrides`` of an envelope GPS sample: rotor lags (up, down; s), the IMU's gyro
    and accelerometer noise densities and bias walks, the baro and magnetometer noise, and the
    GPS horizontal, vertical and velocity noise, as the campaign's row lists them."""
    return {"rotors": {"time_constant_s": rotors_s[0], "time_constant_down_s": rotors_s[1]},
            "sensors": {"imu": dict(zip(("gyro_noise_density_rad_s_rthz", "gyro_bias_random_walk_rad_s2_rthz",
                                         "accel_noise_density_m_s2_rthz", "accel_bias_random_walk_m_s3_rthz"), imu)),
                        "baro": {"alt_noise_std_m": baro_m},
                        "mag": {"heading_noise_std_rad": mag[0], "field_noise_std_gauss": mag[1]},
                        "position_source": "gps",
                        "gps": dict(zip(("pos_noise_std_m", "pos_noise_std_vertical_m", "vel_noise_std_m_s"), gps))}}


CORNERS = {
    # lift-off from the ground into a figure eight in 6 m/s wind, a 2.5 m/s gust during the
    # lift-off, Dryden 0.8, model +3 % mass and +12 % inertia, 30/40 ms rotors
    "liftoff_wind6_gust": dict(
        vehicle_overrides={"sensors": MOCAP, "rotors": {"time_constant_s": 0.03, "time_constant_down_s": 0.04}},
        model_error={"mass_scale": 1.03, "inertia_scale": 1.12},
        start={"pos_ned_m": [0.0, 0.0, 0.0]}, reference=FIGURE8,
        wind={"steady_ned_m_s": [6.0, 0.0, 0.0],
              "gusts": [{"start_s": 1.0, "duration_s": 2.0, "peak_ned_m_s": [0.0, 2.5, 0.0]}],
              "dryden": {"intensity_m_s": 0.8, "length_scale_m": 100.0, "airspeed_m_s": 5.0}},
        duration_s=25.0, metrics_after_s=8.0),
    "circle_30deg_noise": dict(
        vehicle_overrides={"sensors": MOCAP}, start={"pos_ned_m": [2.0, 0.0, -2.0]},
        reference=CIRCLE_30DEG, duration_s=20.0, metrics_after_s=6.0),
    # a figure eight entered at full speed (2.2 m/s) from a hover: a velocity step
    "velocity_step": dict(
        vehicle_overrides={"sensors": CLEAN_MOCAP}, start={"pos_ned_m": [0.0, 0.0, -2.0]},
        reference={**FIGURE8, "half_length_m": 4.0, "width_m": 2.0}, duration_s=20.0, metrics_after_s=0.0),
    # a 5 m position step from a hover, all of it (metrics from the step on)
    "position_step_5m": dict(
        vehicle_overrides={"sensors": MOCAP}, start={"pos_ned_m": [0.0, 0.0, -2.0]},
        reference={"kind": "step", "start_ned_m": [0.0, 0.0, -2.0], "target_ned_m": [5.0, 0.0, -2.0], "t_step_s": 5.0},
        duration_s=20.0, metrics_after_s=5.0),
    # take-off from the ground into the figure eight on GPS, with the defaults (no preset)
    "gps_takeoff": dict(
        vehicle_overrides={"sensors": {"position_source": "gps"}},
        start={"pos_ned_m": [0.0, 0.0, 0.0]}, reference=FIGURE8, duration_s=30.0, metrics_after_s=8.0),
    # take-off on noisy GPS (1.6 × the Iris noise) into waypoints at 1.5 m/s in 2.7 m/s wind
    # (a sampled envelope flight, s11_35): on the ground the estimator's velocity is 0.1-0.25
    # m/s off; without ``lift_off_m`` the GPS loop's tilt demands, held by the ground,
    # saturated the allocation and the vehicle never left it (8.9 m RMS)
    "gps_takeoff_noisy_waypoints": dict(
        vehicle_overrides={"sensors": {"position_source": "gps",
                                       "gps": {"pos_noise_std_m": 0.814, "pos_noise_std_vertical_m": 1.302, "vel_noise_std_m_s": 0.163}},
                           "rotors": {"time_constant_s": 0.032, "time_constant_down_s": 0.024}},
        model_error={"mass_scale": 0.98, "inertia_scale": 1.127},
        start={"pos_ned_m": [9.451, -0.486, 0.0]},
        reference={"kind": "waypoints", "speed_m_s": 1.516, "yaw_rad": -0.355,
                   "points_ned_m": [[9.451, -0.486, -1.869], [8.199, 0.9, -3.799], [8.805, 7.595, -4.997],
                                    [4.616, 7.429, -2.791], [0.923, 1.279, -2.074], [2.99, -1.569, -1.929]]},
        wind={"steady_ned_m_s": [-2.651, -0.514, -0.269]},
        duration_s=25.0, metrics_after_s=8.0, seed=36),
    # one rotor loses 15 % of its thrust at t = 8 s on a helix in 3 m/s wind
    "rotor_loss_15": dict(
        vehicle_overrides={"sensors": MOCAP}, start={"pos_ned_m": [2.0, 0.0, -2.0]},
        reference={"kind": "helix", "center_ned_m": [0.0, 0.0, -2.0], "radius_m": 2.0, "climb_m_s": 0.2,
                   "omega_rad_s": 0.5, "ramp_s": 3.0, "yaw": "heading"},
        wind={"steady_ned_m_s": [2.0, 2.0, 0.0]},
        faults=[{"kind": "rotor_thrust_loss", "rotor_index": 0, "fraction": 0.15, "start_s": 8.0}],
        duration_s=25.0, metrics_after_s=8.0),
    # the motion-capture fixes drop out for 0.9 s on a helix at 1.6 m/s in 3 m/s wind (the
    # envelope's dropouts: 0-1 s). Fed the frozen fix, the max error grew to 1.5-4 m on the
    # envelope's samples; the stale-fix fallback flies the fused position through it
    "mocap_dropout": dict(
        vehicle_overrides={"sensors": MOCAP}, start={"pos_ned_m": [2.0, 0.0, -2.0]},
        reference={"kind": "helix", "center_ned_m": [0.0, 0.0, -2.0], "radius_m": 2.0, "climb_m_s": 0.2,
                   "omega_rad_s": 0.8, "ramp_s": 3.0, "yaw": "heading"},
        wind={"steady_ned_m_s": [3.0, 0.0, 0.0]},
        faults=[{"kind": "sensor_dropout", "sensor": "position", "start_s": 8.0, "end_s": 8.9}],
        duration_s=15.0, metrics_after_s=6.0),
    # a circle entered at 2.9 m/s from a hover in 5 m/s wind with a rotor 10 % weak: a
    # velocity step the governor anchors on at once (``jump_anchor``)
    "velocity_step_wind_rotor": dict(
        vehicle_overrides={"sensors": MOCAP}, start={"pos_ned_m": ENTRY},
        reference={"kind": "circle", "center_ned_m": [0.0, 0.0, -2.0], "radius_m": 5.0, "omega_rad_s": 0.57,
                   "phase0_rad": 5.22, "ramp_s": 0.0, "delay_s": 2.0, "yaw": 1.67},
        wind={"steady_ned_m_s": [-3.5, 3.5, 0.0]},
        faults=[{"kind": "rotor_thrust_loss", "rotor_index": 1, "fraction": 0.10, "start_s": 1.0}],
        duration_s=12.0, metrics_after_s=0.0),
    # a 1 m circle entered at 0.9 m/s from a hover (envelope row 257): a small velocity step,
    # where the adaptive governor returns fast; its snap budget keeps that within the rotors
    "slow_velocity_step": dict(
        vehicle_overrides={"sensors": MOCAP}, start={"pos_ned_m": [-0.777, 0.632, -3.0]},
        reference={"kind": "circle", "center_ned_m": [0.0, 0.0, -3.0], "radius_m": 1.0, "omega_rad_s": 0.9,
                   "phase0_rad": 2.46, "ramp_s": 0.0, "delay_s": 2.0, "yaw": "heading"},
        duration_s=12.0, metrics_after_s=0.0),
    # engaged at a hover, level, in 5.3 m/s of steady wind (the start of every envelope flight
    # in strong wind): the tilt barrier must let the tilt reach what holding against it takes
    "engaged_in_wind": dict(
        vehicle_overrides={"sensors": MOCAP}, start={"pos_ned_m": [0.0, 0.0, -2.0]},
        reference={"kind": "hover", "pos_ned_m": [0.0, 0.0, -2.0]},
        wind={"steady_ned_m_s": [4.0, -3.5, 0.0]}, duration_s=8.0, metrics_after_s=0.0),
    # a 3.5 m circle at 3.5 m/s (≈ 20-30° of tilt) on GPS (the gps preset), the heading
    # following it, with slow rotors (47/57 ms) and +13 % inertia (a sampled envelope flight):
    # the rate loop at 40 rad/s coned at ≈ 4 Hz, the saturated allocation cut the collective
    # and the vehicle hit the ground (1.73 m RMS); at 25 rad/s it flies
    "gps_circle_slow_rotors": dict(
        vehicle_overrides={"sensors": {"position_source": "gps"},
                           "rotors": {"time_constant_s": 0.047, "time_constant_down_s": 0.057}},
        model_error={"inertia_scale": 1.13}, controller_profile={"preset": "gps"},
        start={"pos_ned_m": [3.5, 0.0, -4.0]},
        reference={"kind": "circle", "center_ned_m": [0.0, 0.0, -4.0], "radius_m": 3.5, "omega_rad_s": 1.0,
                   "ramp_s": 1.0, "yaw": "heading"},
        wind={"steady_ned_m_s": [-1.5, -1.8, 0.0]},
        duration_s=15.0, metrics_after_s=2.0),
    # envelope row 759 (trajectories-gps sample 129, its values to 4 digits): a mild GPS figure
    # eight on 38 ms rotors with 1.37 m of vertical fix noise; five fixes are gated and at
    # 10.5 s the estimator resets to one 1 m off in z. The step rings the injected loop's
    # attitude mode (rate loop, k₃ and the rotors' lag): with the real pole at 2ω and the rate
    # loop at 25 rad/s the torque saturated the allocation, which cut the collective, and the
    # vehicle sank 4 m onto the ground
    "gps_figure8_estimator_reset": dict(
        vehicle_overrides=_sampled_on_gps((0.03781, 0.03544), (0.0001822, 4.755e-05, 0.001653, 0.009192), 0.06097,
                                          (0.016, 0.00669), (0.2647, 1.374, 0.08351)),
        model_error={"mass_scale": 1.001, "inertia_scale": 0.9972, "arm_scale": 0.9617},
        controller_profile={"preset": "gps"}, seed=1536769533,
        start={"pos_ned_m": [0.0, 0.0, -4.096], "yaw_deg": 35.06},
        reference={"kind": "figure8", "center_ned_m": [0.0, 0.0, -4.096], "half_length_m": 2.256, "width_m": 1.583,
                   "omega_rad_s": 1.055, "ramp_s": 3.0, "yaw": "heading"},
        wind={"steady_ned_m_s": [-0.2751, -0.1046, -0.09757],
              "gusts": [{"start_s": 6.146, "duration_s": 2.257, "peak_ned_m_s": [-1.052, 0.1859, 0.3555]}],
              "dryden": {"intensity_m_s": 0.06831, "length_scale_m": 100.0}},
        faults=[{"kind": "rotor_thrust_loss", "rotor_index": 1, "fraction": 0.03501, "start_s": 6.597},
                {"kind": "sensor_dropout", "sensor": "position", "start_s": 12.31, "end_s": 12.39}],
        duration_s=25.0, metrics_after_s=2.0),
    # envelope row 679 (trajectories-gps sample 89, to 4 digits): a 4.5 m circle on GPS
    # (0.72 m / 1.22 m noise) in 4.8 m/s wind with Dryden 0.49, 23/31 ms rotors, −12 % inertia,
    # a 0.76 s dropout at 15.7 s and rotor 3 11 % weak from 18.2 s
    "gps_circle_wind": dict(
        vehicle_overrides=_sampled_on_gps((0.02306, 0.03071), (0.000259, 3.979e-05, 0.002056, 0.0103), 0.1579,
                                          (0.01004, 0.007835), (0.7158, 1.218, 0.1401)),
        model_error={"mass_scale": 0.9949, "inertia_scale": 0.8796, "arm_scale": 0.9602},
        controller_profile={"preset": "gps"}, seed=1520194657,
        start={"pos_ned_m": [-4.494, -0.0348, -4.417], "yaw_deg": -86.35},
        reference={"kind": "circle", "center_ned_m": [0.0, 0.0, -4.417], "radius_m": 4.494, "omega_rad_s": 0.7735,
                   "phase0_rad": 3.149, "ramp_s": 3.0, "yaw": -1.507},
        wind={"steady_ned_m_s": [-4.654, -1.268, -0.251],
              "gusts": [{"start_s": 7.319, "duration_s": 2.077, "peak_ned_m_s": [-0.2524, -0.08441, 0.4138]}],
              "dryden": {"intensity_m_s": 0.4907, "length_scale_m": 100.0}},
        faults=[{"kind": "rotor_thrust_loss", "rotor_index": 3, "fraction": 0.1127, "start_s": 18.23},
                {"kind": "sensor_dropout", "sensor": "position", "start_s": 15.68, "end_s": 16.44}],
        duration_s=25.0, metrics_after_s=2.0),
}

# RMS (m) flown on this branch, seed 1 (unless the corner names one), GPI defaults (PID defaults on the same file) → bound.
# The position step's RMS is mostly the 5 m jump itself (PID 1.197 m).
BOUNDS = {
    "liftoff_wind6_gust": 0.03,  # 0.0101 (PID 0.0426)
    "circle_30deg_noise": 0.07,  # 0.0249 (PID 0.0415)
    "velocity_step": 0.45,  # 0.1516, peak 0.76 m (0.1524 with the former gps preset, the fix schedule's side at engagement) (PID 0.1187, peak 0.71 m); 0.1654, peak 0.82 m with tilt_barrier_rad_s: 8; 0.1571 before the adaptive governor
    "position_step_5m": 1.6,  # 1.2091 (PID 1.1971); 1.2393 with tilt_barrier_rad_s: 8
    "gps_takeoff": 0.4,  # 0.1359 (PID 0.1305); 0.1385 with the former gps preset (real pole at ω, rate loop 25 rad/s); 0.1423 without the gps preset's inner pair (inner_rad_s); 0.1546 with round 1's compensator on the fused position
    "gps_takeoff_noisy_waypoints": 0.5,  # 0.1790 (PID 0.1720; 0.1826 with the former gps preset; 0.1873 without the inner pair); 8.94 with lift_off_m: null
    "rotor_loss_15": 0.03,  # 0.0144 (PID 0.0240); 0.0105 with the rate loop at 40 rad/s
    "mocap_dropout": 0.15,  # 0.0581 (PID 0.0583; 0.0548 with tilt_barrier_rad_s: 8); 1.944 (peak 4.7 m) with stale_fix_s: null
    "velocity_step_wind_rotor": 0.9,  # 0.3099, peak 1.13 m (0.3108 with the former gps preset) (0.3574, peak 1.19 m with tilt_barrier_rad_s: 8; 0.3764 with that and anchor_acc_hz: null) (PID 0.2798, peak 1.10 m); 0.3965 with jump_anchor: false
    "slow_velocity_step": 0.08,  # 0.0564, peak 0.26 m (PID 0.0359, peak 0.18 m); 0.0923, peak 0.38 m with governor_snap_frac: null
    "engaged_in_wind": 0.115,  # 0.0916, peak 0.30 m (0.0950 with the former gps preset) (PID 0.1021, peak 0.34 m); 0.1230, peak 0.40 m with tilt_barrier_rad_s: 8
    "gps_circle_slow_rotors": 0.35,  # 0.1547 (PID 0.1505; 0.1604 with the former gps preset); with the former preset 0.1939 with the inner pair uncapped (inner_lag_product: 0; 57 ms rotors) and 0.469 with rate_loop_rad_s: 40 (it coned)
    "gps_figure8_estimator_reset": 0.3,  # 0.1490, peak 0.34 m (PID 0.1385); 0.932, peak 2.53 m with rate_loop_rad_s: 25 (the real pole at 2ω rang the attitude mode; the full-precision row sat on the ground, 3.22 m); 0.1533 with the former preset (real pole at ω, 25 rad/s)
    "gps_circle_wind": 0.24,  # 0.2013 (PID 0.1996); 0.2674 with the former preset (real pole at ω, rate loop 25 rad/s); 0.2077 with the rate loop at 25
}


def write_corner(name: str, directory: Path, controller: str | None = None) -> Path:
    spec = {"name": name, "vehicle": "iris", "sensor_noise": True, "controller": "gpi",
            "controller_profile": {}, "seed": 1, **CORNERS[name]}
    if controller is not None:  # the same file flown by another controller (for comparison)
        spec["controller"], spec["controller_profile"] = controller, {}
    path = directory / f"{name}.yaml"
    path.write_text(yaml.safe_dump(spec))
    return path


@pytest.mark.timeout(180)
@pytest.mark.parametrize("name", sorted(CORNERS))
def test_gpi_flies_the_envelope_corner(name, tmp_path):
    m = fly(build_flight(load_scenario(write_corner(name, tmp_path))))
    assert not m["crashed"], m["crash_reason"]
    assert math.isfinite(m["rms_pos_err_m"])
    assert m["rms_pos_err_m"] <= BOUNDS[name], m["rms_pos_err_m"]
