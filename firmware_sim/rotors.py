"""Rotors as data: geometry, spin, thrust/torque constants, motor lag and limits; the physics wrench.

Frames and units: body FRD, newtons, newton-metres, seconds. Each rotor pushes along body −z
(up for a level vehicle) with thrust ``T ≥ 0``; its force at ``r = (x, y, z)`` gives the torque
``r × (0, 0, −T) = (−y T, x T, 0)``; its drag (reaction) torque about body z is
``yaw_torque_sign · torque_per_thrust_m · T``. Yaw sign convention (shared with
``quadsitl/control/model.py``): a rotor spinning counter-clockwise seen from above pushes the
body clockwise seen from above, which is +z in FRD, so ``spin: ccw`` → +1, ``spin: cw`` → −1.

Layouts generate the rotor table:

- ``plus``: front, right, back, left, spins alternating from ``first_spin``. With
  ``first_spin: ccw`` this is exactly the TFL paper's thrust mixer, eq. (3) of Akhtar,
  Waslander & Nielsen (CDC 2012), with ``T1`` front, ``T2`` right, ``T3`` back, ``T4`` left:
  ``u_c = ΣT``, ``u_φ = T4 − T2`` (roll torque ``L u_φ``), ``u_θ = T1 − T3`` (pitch torque
  ``L u_θ``), ``u_ψ = T1 − T2 + T3 − T4`` (yaw torque ``u_ψ``: the paper's ``C_z = 1/I_z``
  carries no arm length, i.e. ``torque_per_thrust_m = 1``). See :func:`tfl_mixer_matrix`.
- ``x``: front-right, back-right, back-left, front-left (clockwise seen from above), spins
  alternating from ``first_spin``; arms at ±45°.

Motor dynamics: a first-order lag on thrust (``time_constant_s`` spinning up,
``time_constant_down_s`` spinning down), integrated exactly over each physics step, after
clipping the command to ``[min_thrust_n, max_thrust_n]``. A thrust-loss fault scales a rotor's
delivered thrust (and so its drag torque) by ``1 − fraction``.
"""

from __future__ import annotations

import enum
import math
from collections.abc import Sequence
from dataclasses import dataclass

from firmware_sim.rigid_body import KernelConstants
from firmware_sim.rotations import Vec3


class Spin(enum.Enum):
    CW = "cw"
    CCW = "ccw"


class LayoutKind(enum.Enum):
    PLUS = "plus"
    X = "x"


@dataclass(frozen=True, slots=True, kw_only=True)
class RotorSpec:
    """One rotor of the profile's ``rotors:`` table."""

    pos_frd_m: Vec3
    spin: Spin
    max_thrust_n: float
    min_thrust_n: float = 0.0
    time_constant_s: float = 0.02  # first-order thrust lag, spinning up
    time_constant_down_s: float | None = None  # spinning down; None: same as up
    torque_per_thrust_m: float = 0.016  # drag torque / thrust (N·m per N)
    # thrust = k ω² (N per (rad/s)²): informational, for rotor-speed telemetry; None if unknown
    thrust_coeff_n_s2_rad2: float | None = None

    def __post_init__(self) -> None:
        if not self.max_thrust_n > 0.0:
            raise ValueError("max_thrust_n: must be > 0")
        if not 0.0 <= self.min_thrust_n < self.max_thrust_n:
            raise ValueError("min_thrust_n: must be >= 0 and < max_thrust_n")
        if not self.time_constant_s > 0.0:
            raise ValueError("time_constant_s: must be > 0")
        if self.time_constant_down_s is not None and not self.time_constant_down_s > 0.0:
            raise ValueError("time_constant_down_s: must be > 0")
        if not self.torque_per_thrust_m >= 0.0:
            raise ValueError("torque_per_thrust_m: must be >= 0")
        if self.thrust_coeff_n_s2_rad2 is not None and not self.thrust_coeff_n_s2_rad2 > 0.0:
            raise ValueError("thrust_coeff_n_s2_rad2: must be > 0")

    @property
    def yaw_torque_sign(self) -> int:
        """+1 for ccw (pushes the body to +z FRD), −1 for cw; see the module docstring."""
        return 1 if self.spin is Spin.CCW else -1

    @property
    def tau_down_s(self) -> float:
        return self.time_constant_s if self.time_constant_down_s is None else self.time_constant_down_s


@dataclass(frozen=True, slots=True, kw_only=True)
class LayoutSpec:
    """A symmetric ``plus`` or ``x`` quadrotor: four identical rotors on arms of one length."""

    kind: LayoutKind
    arm_length_m: float
    max_thrust_n: float
    first_spin: Spin = Spin.CCW
    height_frd_m: float = 0.0  # rotor plane offset along body z (negative: above the c.o.m.)
    min_thrust_n: float = 0.0
    time_constant_s: float = 0.02
    time_constant_down_s: float | None = None
    torque_per_thrust_m: float = 0.016
    thrust_coeff_n_s2_rad2: float | None = None

    def __post_init__(self) -> None:
        if not self.arm_length_m > 0.0:
            raise ValueError("arm_length_m: must be > 0")
        self.rotors()  # validates the rotor fields here, so errors name the layout

    def rotors(self) -> tuple[RotorSpec, ...]:
        L = self.arm_length_m
        if self.kind is LayoutKind.PLUS:
            xy = [(L, 0.0), (0.0, L), (-L, 0.0), (0.0, -L)]
        else:
            d = L / math.sqrt(2.0)
            xy = [(d, d), (-d, d), (-d, -d), (d, -d)]
        other = Spin.CW if self.first_spin is Spin.CCW else Spin.CCW
        return tuple(
            RotorSpec(
                pos_frd_m=(x, y, self.height_frd_m),
                spin=self.first_spin if i % 2 == 0 else other,
                max_thrust_n=self.max_thrust_n,
                min_thrust_n=self.min_thrust_n,
                time_constant_s=self.time_constant_s,
                time_constant_down_s=self.time_constant_down_s,
                torque_per_thrust_m=self.torque_per_thrust_m,
                thrust_coeff_n_s2_rad2=self.thrust_coeff_n_s2_rad2,
            )
            for i, (x, y) in enumerate(xy)
        )


def tfl_mixer_matrix() -> tuple[tuple[float, ...], ...]:
    """Eq. (3) of the TFL paper: ``(u_c, u_φ, u_θ, u_ψ) = M (T1, T2, T3, T4)``.

    Rebuilt from the garbled extraction (16 entries, column order) and checked against the
    physics: with the ``plus`` layout above, ``wrench_from_thrusts`` gives
    ``(u_c, L u_φ, L u_θ, u_ψ · torque_per_thrust_m)``.
    """
    return (
        (1.0, 1.0, 1.0, 1.0),
        (0.0, -1.0, 0.0, 1.0),
        (1.0, 0.0, -1.0, 0.0),
        (1.0, -1.0, 1.0, -1.0),
    )


def wrench_matrix(rotors: Sequence[RotorSpec]) -> tuple[tuple[float, ...], ...]:
    """Rows map rotor thrusts to (collective thrust, τx, τy, τz) in body FRD."""
    return (
        tuple(1.0 for _ in rotors),
        tuple(-r.pos_frd_m[1] for r in rotors),
        tuple(r.pos_frd_m[0] for r in rotors),
        tuple(r.yaw_torque_sign * r.torque_per_thrust_m for r in rotors),
    )


def wrench_from_thrusts(
    rotors: Sequence[RotorSpec], thrusts_n: Sequence[float]
) -> tuple[float, Vec3]:
    """Physics side: rotor thrusts → (collective thrust along body −z, torque FRD)."""
    if len(thrusts_n) != len(rotors):
        raise ValueError(f"expected {len(rotors)} rotor thrusts, got {len(thrusts_n)}")
    f = tx = ty = tz = 0.0
    for r, t in zip(rotors, thrusts_n):
        f += t
        tx -= r.pos_frd_m[1] * t
        ty += r.pos_frd_m[0] * t
        tz += r.yaw_torque_sign * r.torque_per_thrust_m * t
    return f, (tx, ty, tz)


class RotorBank:
    """Motor states: commanded thrust → clipped → first-order lag → thrust loss → wrench.

    Plain floats: ``state`` (each rotor's thrust after the lag, before any loss) and ``loss``
    (the fraction each delivers) are tuples. :meth:`step` is the readable loop; the simulator
    flies ``kernel_source``, the same arithmetic unrolled for this rotor table as a pure
    function ``rotor_step(state, loss, cmd_n, kernel_constants) -> (state', thrust, τx, τy, τz)`` (compiled
    with the rigid body, ``firmware_sim.rigid_body.make_physics``); :meth:`step_fast` runs
    its Python form.
    """

    __slots__ = ("rotors", "n", "state", "loss", "_lo", "_hi", "_a_up", "_a_down",
                 "_cx", "_cy", "_cz", "_dt_s", "kernel_source", "kernel_constants", "_kernel")

    def __init__(self, rotors: Sequence[RotorSpec], dt_s: float,
                 initial_thrust_n: Sequence[float] | None = None) -> None:
        self.rotors = tuple(rotors)
        self.n = len(self.rotors)
        self._dt_s = dt_s
        self._lo = [r.min_thrust_n for r in self.rotors]
        self._hi = [r.max_thrust_n for r in self.rotors]
        # exact discretisation of dT/dt = (T_cmd − T)/τ with T_cmd held over the step
        self._a_up = [1.0 - math.exp(-dt_s / r.time_constant_s) for r in self.rotors]
        self._a_down = [1.0 - math.exp(-dt_s / r.tau_down_s) for r in self.rotors]
        self.loss = (1.0,) * self.n
        m = wrench_matrix(self.rotors)
        self._cx, self._cy, self._cz = list(m[1]), list(m[2]), list(m[3])
        self.state = ((0.0,) * self.n if initial_thrust_n is None
                      else tuple(float(t) for t in initial_thrust_n))
        if len(self.state) != self.n:
            raise ValueError(f"expected {self.n} initial rotor thrusts")
        self.kernel_source, self.kernel_constants = self._kernel_source()
        ns: dict = {}
        exec(compile(self.kernel_source, "<firmware_sim.rotors step>", "exec"), ns)  # noqa: S102
        self._kernel = ns["rotor_step"]

    @property
    def thrust_n(self) -> list[float]:
        """Each rotor's thrust after the lag, before any thrust loss (a copy)."""
        return list(self.state)

    def set_thrust_loss(self, rotor_index: int, fraction: float) -> None:
        if not 0 <= rotor_index < self.n:
            raise ValueError(f"rotor_index {rotor_index} out of range 0..{self.n - 1}")
        if not 0.0 <= fraction <= 1.0:
            raise ValueError("thrust loss fraction must be in [0, 1]")
        loss = list(self.loss)
        loss[rotor_index] = 1.0 - fraction
        self.loss = tuple(loss)

    def step(self, cmd_n: Sequence[float]) -> tuple[float, float, float, float]:
        """Advance the motors one step; return the wrench (thrust, τx, τy, τz) they deliver.

        The readable loop; ``kernel_source`` is the same computation as straight-line code
        for this rotor table, and tests check the two agree.
        """
        th = list(self.state)
        lo, hi, aup, adn, loss = self._lo, self._hi, self._a_up, self._a_down, self.loss
        cx, cy, cz = self._cx, self._cy, self._cz
        f = tx = ty = tz = 0.0
        for i in range(self.n):
            c = cmd_n[i]
            if not c >= lo[i]:  # also catches NaN: an unusable command idles the motor
                c = lo[i]
            elif c > hi[i]:
                c = hi[i]
            t = th[i]
            t += (c - t) * (aup[i] if c > t else adn[i])
            th[i] = t
            t *= loss[i]
            f += t
            tx += cx[i] * t
            ty += cy[i] * t
            tz += cz[i] * t
        self.state = tuple(th)
        return f, tx, ty, tz

    def step_fast(self, cmd_n: Sequence[float]) -> tuple[float, float, float, float]:
        """:meth:`step` through the unrolled kernel (its Python form)."""
        self.state, f, tx, ty, tz = self._kernel(self.state, self.loss, cmd_n, self.kernel_constants)
        return f, tx, ty, tz

    def _kernel_source(self) -> tuple[str, tuple[float, ...]]:
        """``rotor_step(state, loss, cmd_n, k)``: :meth:`step` unrolled for this rotor table,
        no loop and no list (≈ 40 % cheaper in Python; compilable), and its constants ``k``.
        The source depends only on the rotor count and which wrench coefficients are zero
        (those terms are left out); limits, lags and coefficients are in ``k``."""
        n = self.n
        th = ", ".join(f"th{i}" for i in range(n)) + ("," if n == 1 else "")
        ls = ", ".join(f"l{i}" for i in range(n)) + ("," if n == 1 else "")
        const = KernelConstants()
        L = []
        for i in range(n):
            lo, hi = const(f"lo{i}", self._lo[i]), const(f"hi{i}", self._hi[i])
            au, ad = const(f"au{i}", self._a_up[i]), const(f"ad{i}", self._a_down[i])
            L += [f"    c = cmd_n[{i}]",
                  f"    if not c >= {lo}: c = {lo}",
                  f"    elif c > {hi}: c = {hi}",
                  f"    t = th{i}",
                  f"    t += (c - t) * ({au} if c > t else {ad})",
                  f"    th{i} = t",
                  f"    t{i} = t * l{i}"]

        def lin(axis: str, coefs: list[float]) -> str:
            return " + ".join(f"{const(f'c{axis}{i}', c)} * t{i}" for i, c in enumerate(coefs) if c) or "0.0"

        total = " + ".join(f"t{i}" for i in range(n))
        L.append(f"    return ({th}), {total}, {lin('x', self._cx)}, {lin('y', self._cy)}, {lin('z', self._cz)}")
        head = ["def rotor_step(state, loss, cmd_n, k):", const.unpack_line("k"),
                f"    {th} = state", f"    {ls} = loss"]
        return "\n".join(head + L) + "\n", tuple(const.values)

    def delivered_thrust_n(self) -> tuple[float, ...]:
        """Actual thrust per rotor after the lag and any thrust-loss fault."""
        return tuple(t * k for t, k in zip(self.state, self.loss))
