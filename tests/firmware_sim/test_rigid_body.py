"""Rigid body: the fast float kernel against a readable numpy reference, and analytic oracles."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from firmware_sim.bus import ActuatorCommand
from firmware_sim.profile import load_vehicle_profile
from firmware_sim.rigid_body import make_physics, make_rk4, make_state
from firmware_sim.rotors import RotorBank
from firmware_sim.simulator import Simulator

# --------------------------------------------------------------------------- reference


def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def dcm(q):
    """R_ned_frd = I + 2 w [v]× + 2 [v]×² (Rodrigues form of a unit quaternion)."""
    w, v = q[0], q[1:]
    return np.eye(3) + 2.0 * w * skew(v) + 2.0 * skew(v) @ skew(v)


def ref_deriv(x, thrust, torque, wind, m, J, g, cl, cq, ca):
    """Newton–Euler in vector form (the readable twin of rigid_body's kernel)."""
    v, q, w = x[3:6], x[6:10], x[10:13]
    R = dcm(q)
    u_b = R.T @ (v - wind)  # air-relative velocity, body
    f_b = -(cl + cq * np.abs(u_b)) * u_b + np.array([0.0, 0.0, -thrust])
    a = R @ f_b / m + np.array([0.0, 0.0, g])
    qw, qv = q[0], q[1:]
    qdot = 0.5 * np.concatenate(([-qv @ w], qw * w + np.cross(qv, w)))  # ½ q ⊗ (0, ω)
    wdot = np.linalg.solve(J, torque - np.cross(w, J @ w) - ca * w)
    return np.concatenate((v, a, qdot, wdot))


def test_dcm_convention_matches_scipy() -> None:
    q = np.array([0.8, 0.1, -0.3, 0.5])
    q /= np.linalg.norm(q)
    R = Rotation.from_quat([q[1], q[2], q[3], q[0]]).as_matrix()
    np.testing.assert_allclose(dcm(q), R, atol=1e-14)


def ref_rk4(x, dt, *args):
    k1 = ref_deriv(x, *args)
    k2 = ref_deriv(x + 0.5 * dt * k1, *args)
    k3 = ref_deriv(x + 0.5 * dt * k2, *args)
    k4 = ref_deriv(x + dt * k3, *args)
    y = x + dt / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4)
    y[6:10] /= np.linalg.norm(y[6:10])
    return y


J_FULL = np.array([[0.03, -0.002, 0.001], [-0.002, 0.035, 0.0015], [0.001, 0.0015, 0.06]])
CL, CQ, CA = np.array([0.5, 0.6, 0.1]), np.array([0.03, 0.04, 0.13]), np.array([0.001, 0.002, 0.003])


AIRFRAMES = {
    "full tensor, all drag": (J_FULL, CL, CQ, CA),
    "diagonal, no drag": (np.diag([1.0, 1.0, 1.0]), np.zeros(3), np.zeros(3), np.zeros(3)),
    "diagonal, linear drag only": (np.diag([0.029, 0.029, 0.055]), CL, np.zeros(3), np.zeros(3)),
    "diagonal, quadratic drag only": (np.diag([0.02, 0.03, 0.05]), np.zeros(3), CQ, np.zeros(3)),
}


@pytest.mark.parametrize("jit", [False, True], ids=["python", "compiled"])
@pytest.mark.parametrize("airframe", AIRFRAMES)
@pytest.mark.parametrize("seed", range(4))
def test_fast_kernel_matches_numpy_reference(seed: int, airframe: str, jit: bool) -> None:
    # The generated kernel drops zero terms per airframe: check every branch, both as
    # Python and as the numba-compiled kernel the simulator uses.
    J, cl, cq, ca = AIRFRAMES[airframe]
    rng = np.random.default_rng(seed)
    m, g, dt = 1.7, 9.81, 0.01
    step, sf = make_rk4(m, J.tolist(), g, [float(c) for c in cl], [float(c) for c in cq],
                        [float(c) for c in ca], jit=jit)
    q = rng.normal(size=4)
    q /= np.linalg.norm(q)
    x = np.concatenate((rng.normal(size=3), 3 * rng.normal(size=3), q, 2 * rng.normal(size=3)))
    thrust, torque, wind = 20 * rng.random(), 0.2 * rng.normal(size=3), 2 * rng.normal(size=3)
    y_fast = np.array(step(tuple(float(c) for c in x), float(thrust), *map(float, torque),
                           *map(float, wind), dt))
    y_ref = ref_rk4(x.copy(), dt, thrust, torque, wind, m, J, g, cl, cq, ca)
    np.testing.assert_allclose(y_fast, y_ref, rtol=0, atol=1e-12)
    # specific force = what the accelerometer feels: R^T (a − g ẑ)
    a = ref_deriv(x, thrust, torque, wind, m, J, g, cl, cq, ca)[3:6]
    f_ref = dcm(x[6:10]).T @ (a - np.array([0.0, 0.0, g]))
    np.testing.assert_allclose(sf(tuple(float(c) for c in x), float(thrust), *map(float, wind)),
                               f_ref, rtol=0, atol=1e-12)


def test_quaternion_stays_unit_over_a_long_tumble() -> None:
    step, _ = make_rk4(1.0, J_FULL.tolist(), 9.8)
    s = make_state((0, 0, -10), (0, 0, 0), (1, 0, 0, 0), (3.0, -2.0, 5.0))
    for _ in range(5000):
        s = step(s, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.001)
    assert abs(math.sqrt(sum(c * c for c in s[6:10])) - 1.0) < 1e-14
    # torque-free: angular momentum in the world frame is conserved
    R = Rotation.from_quat([s[7], s[8], s[9], s[6]]).as_matrix()
    L0 = J_FULL @ np.array([3.0, -2.0, 5.0])
    np.testing.assert_allclose(R @ (J_FULL @ np.array(s[10:13])), L0, atol=1e-9)


def test_free_fall_follows_half_g_t_squared() -> None:
    p = load_vehicle_profile("tfl-paper")  # no drag
    sim = Simulator(p, initial_pos_ned_m=(0.0, 0.0, -100.0))
    cmd = ActuatorCommand(t_us=0, rotor_thrust_n=(0.0,) * 4)
    for k in range(2000):
        sim.step_physics(k * 1000, cmd)
    t = 2.0
    tr = sim.truth
    assert tr.pos_ned_m[2] == pytest.approx(-100.0 + 0.5 * p.gravity_m_s2 * t * t, abs=1e-9)
    assert tr.vel_ned_m_s[2] == pytest.approx(p.gravity_m_s2 * t, abs=1e-9)
    # an ideal accelerometer reads zero in free fall
    assert max(abs(c) for c in tr.specific_force_frd_m_s2) < 1e-12


@pytest.mark.parametrize("axis", [0, 1, 2])
def test_angular_acceleration_is_inverse_inertia_times_torque(axis: int) -> None:
    step, _ = make_rk4(1.0, J_FULL.tolist(), 9.8)
    tau = np.zeros(3)
    tau[axis] = 0.05
    dt = 1e-4
    s = step(make_state((0, 0, -1)), 9.8, *tau, 0.0, 0.0, 0.0, dt)
    alpha = np.array(s[10:13]) / dt
    np.testing.assert_allclose(alpha, np.linalg.solve(J_FULL, tau), rtol=1e-6, atol=1e-12)


@pytest.mark.parametrize(("axis", "delta"), [(0, 0.4), (1, 0.4), (2, 0.2)])
def test_rotor_differential_gives_paper_angular_acceleration(axis: int, delta: float) -> None:
    # Given the TFL vehicle hovering with motors settled at a thrust differential,
    # the body accelerates about one axis at τ / I (Ix = Iy = Iz = 1, L = 0.3, yaw coeff 1).
    p = load_vehicle_profile("tfl-paper")
    h = p.hover_thrust_per_rotor_n
    T = {0: (h, h - delta, h, h + delta),          # roll: L (T4 − T2)
         1: (h + delta, h, h - delta, h),          # pitch: L (T1 − T3)
         2: (h + delta, h - delta, h + delta, h - delta)}[axis]  # yaw: T1 − T2 + T3 − T4
    expected = {0: 0.3 * 2 * delta, 1: 0.3 * 2 * delta, 2: 4 * delta}[axis]
    sim = Simulator(p, initial_pos_ned_m=(0, 0, -5), initial_rotor_thrust_n=T)
    n = 100
    for k in range(n):
        sim.step_physics(k * 1000, ActuatorCommand(t_us=k * 1000, rotor_thrust_n=T))
    rate = sim.truth.rate_frd_rad_s
    assert rate[axis] == pytest.approx(expected * n * 1e-3, rel=1e-3)
    assert max(abs(r) for i, r in enumerate(rate) if i != axis) < 1e-9


@pytest.mark.parametrize("name", ["tfl-paper", "iris"])
def test_hover_equilibrium_drifts_less_than_a_millimetre_in_ten_seconds(name: str) -> None:
    p = load_vehicle_profile(name)
    h = p.mass_kg * p.gravity_m_s2 / 4.0
    T = (h,) * 4
    sim = Simulator(p, initial_pos_ned_m=(1.0, 2.0, -3.0), initial_yaw_rad=0.7,
                    initial_rotor_thrust_n=T)
    for k in range(10_000):
        sim.step_physics(k * 1000, ActuatorCommand(t_us=k * 1000, rotor_thrust_n=T))
    tr = sim.truth
    drift = math.dist(tr.pos_ned_m, (1.0, 2.0, -3.0))
    assert drift < 1e-3
    assert tr.rotor_thrust_n == pytest.approx(T, abs=1e-12)
    assert not tr.on_ground and sim.drain_events() == []


def test_wind_acts_through_drag_and_the_vehicle_drifts_to_wind_speed() -> None:
    from firmware_sim.environment import WindConfig

    p = load_vehicle_profile("iris")
    h = p.hover_thrust_per_rotor_n
    sim = Simulator(p, wind=WindConfig(steady_ned_m_s=(2.0, -1.0, 0.0)),
                    initial_pos_ned_m=(0, 0, -10), initial_rotor_thrust_n=(h,) * 4)
    for k in range(30_000):  # 30 s ≫ m / c_lin ≈ 2.7 s
        sim.step_physics(k * 1000, ActuatorCommand(t_us=k * 1000, rotor_thrust_n=(h,) * 4))
    v = sim.truth.vel_ned_m_s
    assert v[0] == pytest.approx(2.0, abs=1e-3) and v[1] == pytest.approx(-1.0, abs=1e-3)


def test_compiled_kernel_is_cached_on_disk_and_agrees_with_python(tmp_path, monkeypatch) -> None:
    from firmware_sim import rigid_body

    monkeypatch.setenv("QUADSITL_KERNEL_CACHE", str(tmp_path))
    py_step, py_sf = make_rk4(1.3, J_FULL.tolist(), 9.8, (0.5, 0.6, 0.1), (0.03, 0.04, 0.13), jit=False)
    k = rigid_body.constants_array(py_step.constants)
    kernels = rigid_body._cached_kernel(py_step.rk4_source, ("rk4_step", "specific_force"), k)
    assert kernels is not None
    kernel, sf = kernels["rk4_step"], kernels["specific_force"]
    written = list(tmp_path.glob("rk4_*.py"))
    assert len(written) == 1 and written[0].read_text() == py_step.rk4_source
    assert list((tmp_path / "__pycache__").glob("*.nbi")), "numba wrote no cache index"
    s = make_state((1.0, 2.0, -3.0), (0.5, -0.2, 0.1), (0.9, 0.1, -0.2, 0.3), (0.4, -0.5, 0.6))
    s = s[:6] + tuple(c / math.sqrt(sum(q * q for q in s[6:10])) for c in s[6:10]) + s[10:]
    args = (12.0, 0.01, -0.02, 0.005, 1.0, -0.5, 0.2, 0.001)
    # the same operations; LLVM may round the last bit differently (e.g. ** 0.5 vs sqrt)
    np.testing.assert_allclose(kernel(s, *args, k), py_step(s, *args), rtol=1e-14, atol=1e-15)
    np.testing.assert_allclose(sf(s, 12.0, 1.0, -0.5, 0.2, k), py_sf(s, 12.0, 1.0, -0.5, 0.2),
                               rtol=1e-14, atol=1e-15)


@pytest.mark.parametrize("vehicle", ["iris", "tfl-paper"])
def test_physics_step_is_the_three_kernels_in_turn_bit_for_bit(vehicle: str) -> None:
    # The airborne step the simulator flies (one compiled call) against the rotor step's
    # Python form, then the compiled RK4 and specific force, as the simulator called them
    # before: same operations, so the same bits (==), on seeded states and commands.

    p = load_vehicle_profile(vehicle)
    d = p.drag
    bank = RotorBank(p.rotors, dt_s=0.001)
    bank.set_thrust_loss(1, 0.25)
    args = (p.mass_kg, p.inertia_kg_m2, p.gravity_m_s2, d.linear_frd_n_s_m,
            d.quadratic_frd_n_s2_m2, d.angular_frd_n_m_s_rad, bank.kernel_source, bank.kernel_constants)
    jit, k, kr = make_physics(*args)
    py, k_py, kr_py = make_physics(*args, jit=False)
    assert tuple(k) == k_py and tuple(kr) == kr_py == bank.kernel_constants
    assert hasattr(jit["physics_step"], "py_func"), "the physics step is not compiled"
    rng = np.random.default_rng(3)
    state, loss = bank.state, bank.loss
    for _ in range(300):
        q = rng.normal(size=4)
        s = tuple(float(x) for x in (*rng.normal(size=6), *(q / np.linalg.norm(q)),
                                     *rng.normal(size=3)))
        cmd = tuple(float(x) for x in rng.uniform(-1.0, 1.2 * p.rotors[0].max_thrust_n, len(p.rotors)))
        wind = tuple(float(x) for x in rng.normal(size=3))
        got = jit["physics_step"](s, state, loss, cmd, *wind, 0.001, k, kr)
        th, thrust, tx, ty, tz = py["rotor_step"](state, loss, cmd, kr_py)
        assert jit["rotor_step"](state, loss, cmd, kr) == (th, thrust, tx, ty, tz)
        s1 = jit["rk4_step"](s, thrust, tx, ty, tz, *wind, 0.001, k)
        assert got == (s1, th, thrust, jit["specific_force"](s1, thrust, *wind, k))
        state = th


def test_airframes_of_one_structure_share_one_compiled_kernel(tmp_path, monkeypatch) -> None:
    # A campaign samples mass, inertia, arm length and rotor lags: the generated source is
    # the airframe's structure only, its constants are arguments, so every such vehicle flies
    # the one compile (one disk-cache module) on its own constants, as its Python kernel does.
    import dataclasses

    from firmware_sim import rigid_body

    monkeypatch.setenv("QUADSITL_KERNEL_CACHE", str(tmp_path))
    p = load_vehicle_profile("iris")
    d = p.drag
    (jx, _, _), (_, jy, _), (_, _, jz) = p.inertia_kg_m2
    variants = []
    for scale in (1.0, 1.3):
        rotors = [dataclasses.replace(r, pos_frd_m=tuple(scale * x for x in r.pos_frd_m),
                                      time_constant_s=scale * r.time_constant_s) for r in p.rotors]
        bank = RotorBank(rotors, dt_s=0.001)
        inertia = ((scale * jx, 0.0, 0.0), (0.0, scale * 1.1 * jy, 0.0), (0.0, 0.0, scale * jz))
        args = (scale * p.mass_kg, inertia, p.gravity_m_s2, d.linear_frd_n_s_m, d.quadratic_frd_n_s2_m2,
                d.angular_frd_n_m_s_rad, bank.kernel_source, bank.kernel_constants)
        variants.append((bank, make_physics(*args), make_physics(*args, jit=False)))
    (b1, (jit1, k1, _), (py1, _, _)), (b2, (jit2, k2, _), (py2, _, _)) = variants
    assert b1.kernel_source == b2.kernel_source and b1.kernel_constants != b2.kernel_constants
    assert py1["rk4_step"].rk4_source == py2["rk4_step"].rk4_source and tuple(k1) != tuple(k2)
    assert all(jit1[n] is jit2[n] for n in jit1), "the second airframe compiled its own kernels"
    assert len(jit1["physics_step"].signatures) == 1
    assert len(list(tmp_path.glob("rk4_*.py"))) <= 1  # (0 if an earlier test compiled it in memory)
    s = make_state((1.0, 2.0, -3.0), (0.5, -0.2, 0.1), (0.9, 0.1, -0.2, 0.3), (0.4, -0.5, 0.6))
    s = s[:6] + tuple(c / math.sqrt(sum(q * q for q in s[6:10])) for c in s[6:10]) + s[10:]
    cmd, wind = (3.0, 5.0, 4.0, 6.0), (1.0, -0.5, 0.2)
    out = []
    for bank, (jit, k, kr), (py, k_py, kr_py) in variants:
        got = jit["physics_step"](s, bank.state, bank.loss, cmd, *wind, 0.001, k, kr)
        ref = py["physics_step"](s, bank.state, bank.loss, cmd, *wind, 0.001, k_py, kr_py)
        assert got[1:3] == ref[1:3]  # the motors: the same bits
        np.testing.assert_allclose(got[0], ref[0], rtol=1e-14, atol=1e-15)
        np.testing.assert_allclose(got[3], ref[3], rtol=1e-14, atol=1e-15)
        out.append(got)
    assert out[0][0] != out[1][0] and out[0][1] != out[1][1]  # each flew its own constants
    assert rigid_body._JIT_KERNELS[py1["rk4_step"].rk4_source]["physics_step"] is jit1["physics_step"]
