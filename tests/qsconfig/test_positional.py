"""qsconfig.positional: the per-tick messages built through their slots are the same objects."""

from __future__ import annotations

import dataclasses

import pytest

from mission.flat_reference import FlatReference, flat_reference
from qsconfig.positional import positional_builder
from quadsitl.control.base import Setpoint, setpoint_of


def test_flat_reference_built_positionally_equals_the_keyword_form() -> None:
    # Given every field distinct, including negative zero and a NaN-free float mix
    args = ((1.0, -2.0, 3.5), (0.1, 0.2, -0.0), (4.0, 5.0, 6.0), (7.0, 8.0, 9.0), (1e-9, -1e9, 2.0),
            0.25, -0.5, 0.75)
    names = [f.name for f in dataclasses.fields(FlatReference)]
    # When built both ways
    fast, slow = flat_reference(*args), FlatReference(**dict(zip(names, args)))
    # Then they are equal, of the same type, field by field, and as frozen
    assert type(fast) is FlatReference and fast == slow and repr(fast) == repr(slow)
    assert all(getattr(fast, n) is getattr(slow, n) for n in names)
    with pytest.raises(dataclasses.FrozenInstanceError):
        fast.yaw_rad = 0.0  # type: ignore[misc]


def test_setpoint_built_positionally_equals_the_keyword_form() -> None:
    ref = FlatReference(pos_ned_m=(0.0, 0.0, -1.0))
    assert setpoint_of("gpi", ref, False) == Setpoint(controller="gpi", ref=ref, armed=False)
    assert setpoint_of("pid", ref, True) == Setpoint(controller="pid", ref=ref)


def test_refuses_classes_it_would_build_wrongly() -> None:
    @dataclasses.dataclass(frozen=True, slots=True)
    class Checked:
        x: float

        def __post_init__(self) -> None:
            if self.x < 0:
                raise ValueError("x < 0")

    @dataclasses.dataclass(slots=True)
    class Mutable:
        x: float

    @dataclasses.dataclass(frozen=True)
    class Unslotted:
        x: float

    for cls in (Checked, Mutable, Unslotted):
        with pytest.raises(TypeError, match=cls.__name__):
            positional_builder(cls)


def test_the_simulators_truth_equals_the_keyword_form() -> None:
    from firmware_sim.bus import TrueState
    from firmware_sim.profile import load_vehicle_profile
    from firmware_sim.simulator import Simulator

    sim = Simulator(load_vehicle_profile("iris"), seed=3, initial_pos_ned_m=(0.0, 0.0, -2.0))
    for _ in range(50):
        sim.step_thrusts(sim.t_us, (2.0, 2.1, 1.9, 2.0))
    tr, s = sim.truth, sim.state
    # each field is what it names (a builder taking them out of order would swap them)
    assert type(tr) is TrueState and tr == TrueState(
        t_us=sim.t_us, pos_ned_m=s[0:3], vel_ned_m_s=s[3:6], q_ned_frd=s[6:10], rate_frd_rad_s=s[10:13],
        specific_force_frd_m_s2=sim.specific_force_frd(), rotor_thrust_n=tr.rotor_thrust_n,
        wind_ned_m_s=(0.0, 0.0, 0.0), on_ground=False)
    assert len(tr.rotor_thrust_n) == 4 and all(1.5 < t < 2.5 for t in tr.rotor_thrust_n)
