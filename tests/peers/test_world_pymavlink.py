"""pymavlink steering the simulated world of ``quadsitl up`` (instance 61, --speed 10, --tlog).

SIM_WIND_SPD raised while hovering: the attitude estimate (ATTITUDE_QUATERNION) leans into
the wind by the angle the vehicle profile's drag model gives for that wind, and the change is
in the tlog like any parameter change. MAV_CMD_INJECT_FAILURE is answered DENIED while
SYS_FAILURE_EN is 0 (the daemon's own refusal, without a client checking the parameter first).
"""

from __future__ import annotations

import math
import time

import pytest

from firmware_sim.profile import load_vehicle_profile

from .daemon_proc import DaemonProcess
from .test_pymavlink_peer import ML, connect, wait

pytestmark = pytest.mark.peer
WIND_M_S = 3.0
WIND_FROM_DEG = 90.0  # from the east: the vehicle must lean east
TILT_TOL_DEG = 0.5  # in-process runs of this hover miss the model by ≤ 0.17° (3 seeds)
AZIMUTH_TOL_DEG = 3.0


def equilibrium_tilt_deg(profile, wind_m_s: float) -> float:
    """Tilt at which thrust holds a vehicle still in a horizontal wind, from the profile.

    At rest the air-relative velocity is −wind; rolled by φ toward the wind, its body
    components are V cos φ (along the lateral axis) and V sin φ (along body z). The lateral
    drag ``(c_lin + c_quad V cos φ) V cos φ`` must equal the weight's lateral component
    ``m g sin φ`` (body z drag and thrust only set the collective). Solved by bisection.
    """
    m, g = profile.mass_kg, profile.gravity_m_s2
    c_lin, c_quad = profile.drag.linear_frd_n_s_m[1], profile.drag.quadratic_frd_n_s2_m2[1]
    lo, hi = 0.0, math.pi / 2
    for _ in range(60):
        phi = 0.5 * (lo + hi)
        u = wind_m_s * math.cos(phi)
        if (c_lin + c_quad * u) * u > m * g * math.sin(phi):
            lo = phi
        else:
            hi = phi
    return math.degrees(0.5 * (lo + hi))


def mean_lean(m, sim_s: float) -> tuple[tuple[float, float, float], float]:
    """The mean thrust direction (unit NED vector) over ``sim_s`` of simulated time, from
    ATTITUDE_QUATERNION (averaging the vector, not the angle, so jitter cancels), and the
    simulated time (s) the window ends at."""
    sn = se = su = 0.0
    t0 = None
    deadline = time.monotonic() + sim_s * 2.0 + 20.0
    while time.monotonic() < deadline:
        q = m.recv_match(type="ATTITUDE_QUATERNION", blocking=True, timeout=0.5)
        if q is None:
            continue
        t0 = q.time_boot_ms if t0 is None else t0
        if q.time_boot_ms - t0 > sim_s * 1000:
            n = math.sqrt(sn * sn + se * se + su * su)
            return (sn / n, se / n, su / n), q.time_boot_ms * 1e-3
        w, x, y, z = q.q1, q.q2, q.q3, q.q4
        sn += -2.0 * (x * z + w * y)  # −(body z) in NED: where the thrust points
        se += -2.0 * (y * z - w * x)
        su += 1.0 - 2.0 * (x * x + y * y)
    raise AssertionError("ATTITUDE_QUATERNION stopped")


def tilt_azimuth_deg(v: tuple[float, float, float]) -> tuple[float, float]:
    return math.degrees(math.atan2(math.hypot(v[0], v[1]), v[2])), math.degrees(math.atan2(v[1], v[0]))


def bias_lean_deg(profile, t_s: float) -> float:
    """3σ of the lean an accelerometer bias puts on the attitude estimate after ``t_s`` of
    simulated time: the profile's bias walks (per axis σ = K_a √t), and in a hover the
    estimator cannot tell a horizontal bias from a tilt, so the estimate leans by ~|b_xy|/g.
    In-process hovers (mission/examples/hover.yaml, calm, seed 1): the estimate's lean
    followed it, 0.04–0.47° over 10–60 s, 0.54–0.84° over 70–120 s, the truth's 0.08–0.29°."""
    k_a = profile.sensors.imu.accel_bias_random_walk_m_s3_rthz
    return math.degrees(3.0 * k_a * math.sqrt(2.0 * t_s) / profile.gravity_m_s2)


def sim_wait(m, sim_s: float) -> None:
    first = wait(m, "ATTITUDE", timeout_s=5.0)
    assert first is not None
    assert wait(m, "ATTITUDE", timeout_s=sim_s * 2.0 + 10.0,
                cond=lambda a: a.time_boot_ms - first.time_boot_ms >= sim_s * 1000) is not None


def command(m, cmd: int, *params: float) -> int:
    p = list(params) + [0.0] * (7 - len(params))
    for _ in range(3):
        m.mav.command_long_send(m.target_system, 1, cmd, 0, *p)
        ack = wait(m, "COMMAND_ACK", timeout_s=2.0, cond=lambda a: a.command == cmd)
        if ack is not None:
            return ack.result
    raise AssertionError(f"no COMMAND_ACK for {cmd}")


def param_set(m, name: str, value: float) -> float:
    m.mav.param_set_send(m.target_system, 1, name.encode(), value, ML.MAV_PARAM_TYPE_REAL32)
    pv = wait(m, "PARAM_VALUE", timeout_s=5.0, cond=lambda v: v.param_id == name)
    assert pv is not None
    return pv.param_value


def test_wind_raised_in_flight_tilts_the_hover_by_the_drag_model(tmp_path):
    tlog = tmp_path / "flight.tlog"
    with DaemonProcess(61, "10", extra=["--tlog", str(tlog)]) as d:
        m = connect(d.gcs_port, d.sysid)
        # the daemon's own refusal (SYS_FAILURE_EN 0 by default)
        assert command(m, ML.MAV_CMD_INJECT_FAILURE, ML.FAILURE_UNIT_SENSOR_GPS, ML.FAILURE_TYPE_OFF, 0) == ML.MAV_RESULT_DENIED
        deadline = time.monotonic() + 20.0
        while command(m, ML.MAV_CMD_COMPONENT_ARM_DISARM, 1) != ML.MAV_RESULT_ACCEPTED:
            assert time.monotonic() < deadline, "never armable"
            sim_wait(m, 1.0)
        assert command(m, ML.MAV_CMD_NAV_TAKEOFF, 0, 0, 0, math.nan, math.nan, math.nan, 488.0 + 10.0) == ML.MAV_RESULT_ACCEPTED
        assert wait(m, "LOCAL_POSITION_NED", timeout_s=30.0, cond=lambda p: p.z < -9.7) is not None
        sim_wait(m, 4.0)
        calm, calm_end_s = mean_lean(m, 10.0)

        assert param_set(m, "SIM_WIND_DIR", WIND_FROM_DEG) == pytest.approx(WIND_FROM_DEG)
        assert param_set(m, "SIM_WIND_SPD", WIND_M_S) == pytest.approx(WIND_M_S)
        sim_wait(m, 8.0)
        windy, _ = mean_lean(m, 20.0)
        pos = wait(m, "LOCAL_POSITION_NED", timeout_s=5.0)
        assert command(m, ML.MAV_CMD_NAV_LAND) == ML.MAV_RESULT_ACCEPTED
    profile = load_vehicle_profile("iris")
    expected = equilibrium_tilt_deg(profile, WIND_M_S)
    # The calm hover's lean is the accelerometer bias's at that simulated time, which the
    # client's timing picks (arming and take-off wait on the wall clock: a loaded machine
    # moves the window later, the bias has walked further; once 0.62° there). The wind's
    # lean is measured against the calm one, so that offset cancels (it walks ~0.2° more in
    # the 30 s between the windows).
    calm_tilt, _ = tilt_azimuth_deg(calm)
    tilt, azimuth = tilt_azimuth_deg((windy[0] - calm[0], windy[1] - calm[1], windy[2]))
    print(f"calm {calm_tilt:.3f} deg (window ending at {calm_end_s:.1f} s), wind {tilt:.3f} deg "
          f"at {azimuth:.2f} deg, model {expected:.3f} deg")
    assert calm_tilt < TILT_TOL_DEG + bias_lean_deg(profile, calm_end_s)
    assert abs(tilt - expected) < TILT_TOL_DEG, (tilt, expected)
    assert abs(azimuth - WIND_FROM_DEG) < AZIMUTH_TOL_DEG, azimuth
    assert math.hypot(pos.x, pos.y) < 1.5  # it held its position against the wind
