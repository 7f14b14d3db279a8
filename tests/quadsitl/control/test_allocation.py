"""Control allocation: exact inverse when feasible, priority desaturation when not."""

from __future__ import annotations

import math

import numpy as np
import pytest

from quadsitl.control.allocation import AllocationError, Allocator, allocate, mixer_matrix, wrench_from_thrusts
from quadsitl.control.base import WrenchCommand
from quadsitl.control.model import RotorModel, VehicleModel

K_YAW = 0.016


def _rotor(x: float, y: float, sign: int, k: float = K_YAW, tmax: float = 9.0) -> RotorModel:
    return RotorModel(
        pos_frd_m=(x, y, 0.0),
        yaw_torque_sign=sign,
        torque_per_thrust_m=k,
        min_thrust_n=0.0,
        max_thrust_n=tmax,
        time_constant_s=0.03,
    )


def _model(rotors: tuple[RotorModel, ...], mass: float = 1.5) -> VehicleModel:
    return VehicleModel(
        mass_kg=mass,
        inertia_kg_m2=((0.029, 0.0, 0.0), (0.0, 0.029, 0.0), (0.0, 0.0, 0.055)),
        gravity_m_s2=9.81,
        rotors=rotors,
        max_tilt_rad=math.radians(35.0),
    )


def x_layout(arm: float = 0.25) -> VehicleModel:
    d = arm / math.sqrt(2.0)
    # PX4 quad-X order: front-right ccw, rear-left ccw, front-left cw, rear-right cw.
    return _model((_rotor(d, d, 1), _rotor(-d, -d, 1), _rotor(d, -d, -1), _rotor(-d, d, -1)))


def plus_layout(arm: float = 0.25) -> VehicleModel:
    return _model((_rotor(arm, 0, 1), _rotor(0, arm, -1), _rotor(-arm, 0, 1), _rotor(0, -arm, -1)))


def tfl_layout() -> VehicleModel:
    # TFL paper section VI: m = 1 kg, L = 0.3 m; rotors 1..4 front, right, back, left.
    return _model(
        (_rotor(0.3, 0, 1, 1.0, 8.0), _rotor(0, 0.3, -1, 1.0, 8.0),
         _rotor(-0.3, 0, 1, 1.0, 8.0), _rotor(0, -0.3, -1, 1.0, 8.0)),
        mass=1.0,
    )


def hexa_layout(arm: float = 0.3) -> VehicleModel:
    rotors = tuple(
        _rotor(arm * math.cos(i * math.pi / 3), arm * math.sin(i * math.pi / 3), 1 if i % 2 else -1)
        for i in range(6)
    )
    return _model(rotors, mass=2.0)


LAYOUTS = {"x": x_layout, "plus": plus_layout, "tfl": tfl_layout, "hexa": hexa_layout}


def _wrench(t: float, tx: float, ty: float, tz: float) -> WrenchCommand:
    return WrenchCommand(thrust_n=t, torque_frd_n_m=(tx, ty, tz))


def _close(w: WrenchCommand, ref: WrenchCommand, tol: float = 1e-9) -> bool:
    return abs(w.thrust_n - ref.thrust_n) < tol and all(
        abs(a - b) < tol for a, b in zip(w.torque_frd_n_m, ref.torque_frd_n_m)
    )


def test_tfl_mixer_is_the_papers_eq3_scaled_by_arm_and_drag_coefficient() -> None:
    # [uc, uφ, uθ, uψ] = M [T1..T4] with M of eq. 3; the moments carry L (and k for yaw).
    m_paper = np.array([[1, 1, 1, 1], [0, -1, 0, 1], [1, 0, -1, 0], [1, -1, 1, -1]], dtype=float)
    b = np.array(mixer_matrix(tfl_layout()))
    np.testing.assert_allclose(b, np.diag([1.0, 0.3, 0.3, 1.0]) @ m_paper, atol=1e-15)


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_feasible_wrench_round_trips(layout: str) -> None:
    model = LAYOUTS[layout]()
    alloc = Allocator(model)
    rng = np.random.default_rng(3)
    hover = model.weight_n
    for _ in range(200):
        # Given a wrench well inside the rotor envelope (hover thrust ± small torques)
        w = _wrench(hover * rng.uniform(0.8, 1.2), *(rng.uniform(-0.2, 0.2, 2)), rng.uniform(-0.05, 0.05))
        thrusts = alloc.allocate(w)
        # Then the geometry gives exactly that wrench back, and nothing was clipped
        assert _close(alloc.wrench_from_thrusts(thrusts), w)
        assert not alloc.last_saturated
        assert all(r.min_thrust_n <= t <= r.max_thrust_n for r, t in zip(model.rotors, thrusts))


def test_module_functions_match_the_allocator_and_hover_splits_evenly() -> None:
    model = x_layout()
    thrusts = allocate(model, _wrench(model.weight_n, 0.0, 0.0, 0.0))
    assert thrusts == pytest.approx((model.weight_n / 4,) * 4, abs=1e-12)
    w = _wrench(14.0, 0.3, -0.2, 0.04)
    assert _close(wrench_from_thrusts(model, allocate(model, w)), w)


def test_torque_signs_follow_frd_geometry() -> None:
    model = x_layout()
    # Positive roll torque (right side down) needs more thrust on the left rotors (y < 0).
    t = allocate(model, _wrench(model.weight_n, 0.2, 0.0, 0.0))
    left = [ti for r, ti in zip(model.rotors, t) if r.pos_frd_m[1] < 0]
    right = [ti for r, ti in zip(model.rotors, t) if r.pos_frd_m[1] > 0]
    assert min(left) > max(right)
    # Positive pitch torque (nose up) needs more thrust on the front rotors.
    t = allocate(model, _wrench(model.weight_n, 0.0, 0.2, 0.0))
    assert min(ti for r, ti in zip(model.rotors, t) if r.pos_frd_m[0] > 0) > max(
        ti for r, ti in zip(model.rotors, t) if r.pos_frd_m[0] < 0
    )


@pytest.mark.parametrize("layout", ["x", "plus", "tfl"])
def test_yaw_is_sacrificed_first(layout: str) -> None:
    model = LAYOUTS[layout]()
    alloc = Allocator(model)
    k = model.rotors[0].torque_per_thrust_m
    hover = model.weight_n
    # Given a feasible thrust + roll/pitch and a yaw torque far beyond what the rotors can give
    w = _wrench(hover, 0.1, -0.1, 100.0 * k * hover)
    got = alloc.wrench_from_thrusts(alloc.allocate(w))
    # Then thrust, roll and pitch are delivered exactly; yaw is reduced, keeping its sign
    assert alloc.last_saturated
    assert got.thrust_n == pytest.approx(hover, abs=1e-9)
    assert got.torque_frd_n_m[:2] == pytest.approx((0.1, -0.1), abs=1e-9)
    assert 0.0 < got.torque_frd_n_m[2] < w.torque_frd_n_m[2]
    # and at least one rotor sits on a limit (the yaw share is the largest that fits)
    thrusts = alloc.allocate(w)
    assert any(
        abs(t - r.max_thrust_n) < 1e-9 or abs(t - r.min_thrust_n) < 1e-9
        for t, r in zip(thrusts, model.rotors)
    )


def test_top_saturation_reduces_thrust_to_keep_roll_pitch() -> None:
    model = x_layout()
    alloc = Allocator(model)
    # Given near-maximum thrust and a large roll torque
    w = _wrench(34.0, 0.8, 0.0, 0.0)
    got = alloc.wrench_from_thrusts(alloc.allocate(w))
    # Then the roll torque is kept whole and the thrust gives way (no airmode: never raised)
    assert got.torque_frd_n_m[0] == pytest.approx(0.8, abs=1e-9)
    assert got.thrust_n < 34.0
    # and the thrust lost is the least possible: the most loaded rotors sit at the limit
    assert max(alloc.allocate(w)) == pytest.approx(9.0, abs=1e-9)


def test_bottom_saturation_scales_roll_pitch_keeping_direction_and_thrust() -> None:
    model = x_layout()
    alloc = Allocator(model)
    # Given a low thrust with a roll/pitch torque too large to fit above zero rotor thrust
    w = _wrench(2.0, 1.0, 0.5, 0.0)
    thrusts = alloc.allocate(w)
    got = alloc.wrench_from_thrusts(thrusts)
    # Then thrust is kept (not raised), torque is scaled along its own direction
    assert got.thrust_n == pytest.approx(2.0, abs=1e-9)
    tx, ty, _ = got.torque_frd_n_m
    assert 0.0 < tx < 1.0 and ty == pytest.approx(0.5 * tx, rel=1e-9)
    assert min(thrusts) == pytest.approx(0.0, abs=1e-9)


@pytest.mark.parametrize("thrust", [-5.0, 0.0, 1e6])
def test_thrust_outside_the_envelope_is_clamped(thrust: float) -> None:
    model = plus_layout()
    alloc = Allocator(model)
    got = alloc.wrench_from_thrusts(alloc.allocate(_wrench(thrust, 0.0, 0.0, 0.0)))
    assert got.thrust_n == pytest.approx(min(max(thrust, 0.0), 36.0), abs=1e-9)


def test_non_finite_wrench_gives_minimum_thrust_not_nan() -> None:
    model = x_layout()
    alloc = Allocator(model)
    thrusts = alloc.allocate(_wrench(math.nan, 0.0, 0.0, 0.0))
    assert thrusts == (0.0, 0.0, 0.0, 0.0) and alloc.last_saturated


def test_random_infeasible_wrenches_stay_within_limits_with_priorities() -> None:
    model = x_layout()
    alloc = Allocator(model)
    rng = np.random.default_rng(11)
    for _ in range(500):
        w = _wrench(rng.uniform(0, 40), *rng.uniform(-2, 2, 2), rng.uniform(-0.5, 0.5))
        thrusts = alloc.allocate(w)
        assert all(0.0 <= t <= 9.0 for t in thrusts)
        got = alloc.wrench_from_thrusts(thrusts)
        # Never more thrust than asked, torques never reversed
        assert got.thrust_n <= max(w.thrust_n, 0.0) + 1e-9
        for g, req in zip(got.torque_frd_n_m, w.torque_frd_n_m):
            assert g * req >= -1e-12 and abs(g) <= abs(req) + 1e-9


def test_degenerate_geometry_is_refused() -> None:
    coaxial = _model(tuple(_rotor(0.0, 0.0, s) for s in (1, -1, 1, -1)))
    with pytest.raises(AllocationError):
        Allocator(coaxial)


# --------------------------------------------------------------------------- tied to physics


def _model_from_specs(specs) -> VehicleModel:
    rotors = tuple(
        RotorModel(
            pos_frd_m=s.pos_frd_m,
            yaw_torque_sign=s.yaw_torque_sign,
            torque_per_thrust_m=s.torque_per_thrust_m,
            min_thrust_n=s.min_thrust_n,
            max_thrust_n=s.max_thrust_n,
            time_constant_s=s.time_constant_s,
        )
        for s in specs
    )
    return _model(rotors)


@pytest.mark.parametrize(
    "kind, arm, k, first_spin",
    [("x", 0.25, 0.016, "ccw"), ("plus", 0.25, 0.016, "cw"), ("plus", 0.3, 1.0, "ccw")],
)
def test_simulator_wrench_from_allocated_thrusts_equals_the_request(kind, arm, k, first_spin) -> None:
    import firmware_sim.rotors as rotors_mod  # our own module: never skipped

    specs = rotors_mod.LayoutSpec(
        kind=rotors_mod.LayoutKind(kind),
        arm_length_m=arm,
        max_thrust_n=9.0,
        first_spin=rotors_mod.Spin(first_spin),
        torque_per_thrust_m=k,
    ).rotors()
    alloc = Allocator(_model_from_specs(specs))
    rng = np.random.default_rng(5)
    for _ in range(100):
        w = _wrench(rng.uniform(10.0, 20.0), *rng.uniform(-0.3, 0.3, 2), rng.uniform(-0.03, 0.03) * k / 0.016)
        thrust, torque = rotors_mod.wrench_from_thrusts(specs, alloc.allocate(w))
        assert thrust == pytest.approx(w.thrust_n, abs=1e-9)
        assert torque == pytest.approx(w.torque_frd_n_m, abs=1e-9)


@pytest.mark.parametrize("layout", sorted(LAYOUTS))
def test_generated_fast_path_equals_the_general_allocation(layout: str) -> None:
    # The unrolled per-vehicle code must give the loops' answer bit for bit, saturation flag
    # included, from well inside the envelope to far outside it (yaw, roll/pitch, thrust).
    model = LAYOUTS[layout]()
    alloc = Allocator(model)
    rng = np.random.default_rng(7)
    hover = model.weight_n
    kinds = {"feasible": 0, "saturated": 0}
    for k in range(3000):
        scale = (0.05, 0.5, 5.0)[k % 3]
        args = (float(hover * rng.uniform(-0.2, 2.5)), *(float(v) for v in scale * rng.normal(size=3)))
        fast = alloc.allocate(_wrench(*args))
        fast_sat = alloc.last_saturated
        general = alloc.allocate_general(*args)
        assert fast == general, args
        assert fast_sat == alloc.last_saturated, args
        kinds["saturated" if fast_sat else "feasible"] += 1
    assert min(kinds.values()) > 300, kinds  # both branches exercised
    nan = alloc.allocate(_wrench(math.nan, 0.0, 0.0, 0.0))
    assert nan == alloc.allocate_general(math.nan, 0.0, 0.0, 0.0) and alloc.last_saturated
