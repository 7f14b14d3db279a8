"""Control allocation: body wrench (collective thrust, torques) ↔ rotor thrusts.

Frames and units: body FRD, newtons and newton-metres; rotor order as in the vehicle model.

The mixer is built from the rotor geometry of ``quadsitl.control.model`` (data, any layout:
``+``, ``X``, the TFL paper's thrust mixer of its eq. 3, hexarotors). A rotor at ``r`` pushing
with thrust ``T`` along body −z gives the force ``(0, 0, −T)`` and the moment
``r × (0, 0, −T) = (−r_y T, r_x T, 0)``, plus its drag torque ``s k T`` about body z
(``s = yaw_torque_sign``, ``k = torque_per_thrust_m``). Stacked over the rotors::

    [thrust, τx, τy, τz]ᵀ = B t,   B[:, i] = (1, −r_y,i, r_x,i, s_i k_i)

``wrench_from_thrusts`` is ``B t``. ``allocate`` applies the pseudo-inverse ``B⁺`` (computed
once, at construction, with numpy) and then desaturates with priorities in the spirit of
PX4's airmode-less sequential desaturation, solved exactly rather than iteratively:

1. Collective thrust is first clamped to what the rotors can give with zero torque.
2. Roll/pitch torque is kept whole if any thrust not above the requested one makes it fit
   (thrust is only ever *reduced* to make room, never raised: no airmode); otherwise the
   roll/pitch torque is scaled down uniformly (its direction kept) by the largest factor that
   fits. Every condition is linear in the scale, so the bound is a min over rotor pairs.
3. Yaw torque is added last and scaled down to what still fits: it is sacrificed first.

Everything per call is plain float arithmetic on precomputed rows (see STYLE.md, hot loop);
the common case runs as straight-line code generated per rotor table.
"""

from __future__ import annotations

import numpy as np

from quadsitl.control.base import WrenchCommand
from quadsitl.control.model import VehicleModel

_EPS = 1e-12


def mixer_matrix(model: VehicleModel) -> tuple[tuple[float, ...], ...]:
    """``B`` (4 × n): rows thrust, τx, τy, τz as functions of the rotor thrusts."""
    rotors = model.rotors
    return (
        tuple(1.0 for _ in rotors),
        tuple(-float(r.pos_frd_m[1]) for r in rotors),
        tuple(float(r.pos_frd_m[0]) for r in rotors),
        tuple(float(r.yaw_torque_sign) * float(r.torque_per_thrust_m) for r in rotors),
    )


class AllocationError(ValueError):
    """The rotor geometry cannot produce every wrench component (mixer rank < 4)."""


class Allocator:
    """Precomputed mixer and pseudo-inverse for one vehicle model."""

    __slots__ = (
        "model",
        "n",
        "_b",
        "_a",
        "_rx",
        "_ry",
        "_rz",
        "_lo",
        "_hi",
        "_lo_a",
        "_hi_a",
        "_t_min",
        "_t_max",
        "_pairs",
        "_rows",
        "_yaw_rows",
        "_fast",
        "last_saturated",
    )

    def __init__(self, model: VehicleModel) -> None:
        if len(model.rotors) < 4:
            raise AllocationError(f"need at least 4 rotors, got {len(model.rotors)}")
        b = np.array(mixer_matrix(model), dtype=float)
        if np.linalg.matrix_rank(b) < 4:
            raise AllocationError("rotor geometry cannot produce thrust, roll, pitch and yaw independently")
        pinv = np.linalg.pinv(b)  # n × 4
        self.model = model
        self.n = len(model.rotors)
        self._b = tuple(tuple(float(v) for v in row) for row in b)
        # Columns of B⁺ as per-rotor tuples: thrust share a_i, and per-unit-torque shares.
        self._a = tuple(float(v) for v in pinv[:, 0])
        self._rx = tuple(float(v) for v in pinv[:, 1])
        self._ry = tuple(float(v) for v in pinv[:, 2])
        self._rz = tuple(float(v) for v in pinv[:, 3])
        if min(self._a) <= _EPS:
            raise AllocationError("every rotor must share in the collective thrust")
        self._lo = tuple(float(r.min_thrust_n) for r in model.rotors)
        self._hi = tuple(float(r.max_thrust_n) for r in model.rotors)
        self._lo_a = tuple(lo / a for lo, a in zip(self._lo, self._a))
        self._hi_a = tuple(hi / a for hi, a in zip(self._hi, self._a))
        # Collective thrust reachable with zero torque.
        self._t_min = max(self._lo_a)
        self._t_max = min(self._hi_a)
        if self._t_min > self._t_max:
            raise AllocationError("rotor limits admit no torque-free thrust")
        self._pairs = tuple((i, j) for i in range(self.n) for j in range(self.n) if i != j)
        # Per-rotor rows for the hot path: (a, B⁺ roll, B⁺ pitch, lo − tol, hi + tol) for the
        # feasibility pass, (B⁺ yaw, lo, hi) for the yaw pass.
        self._rows = tuple(zip(self._a, self._rx, self._ry,
                               (lo - 1e-9 for lo in self._lo), (hi + 1e-9 for hi in self._hi)))
        self._yaw_rows = tuple(zip(self._rz, self._lo, self._hi))
        self.last_saturated = False
        self._fast = self._fast_source_fn()

    # ------------------------------------------------------------------ forward
    def wrench_from_thrusts(self, thrusts: tuple[float, ...]) -> WrenchCommand:
        b0, b1, b2, b3 = self._b
        t = thrust = tx = ty = tz = 0.0
        for i in range(self.n):
            t = thrusts[i]
            thrust += b0[i] * t
            tx += b1[i] * t
            ty += b2[i] * t
            tz += b3[i] * t
        return WrenchCommand(thrust_n=thrust, torque_frd_n_m=(tx, ty, tz))

    # ------------------------------------------------------------------ inverse
    def allocate(self, wrench: WrenchCommand) -> tuple[float, ...]:
        """Rotor thrusts for ``wrench``; exact when feasible, else desaturated by priority."""
        tx, ty, tz = wrench.torque_frd_n_m
        return self._fast(wrench.thrust_n, tx, ty, tz)

    def allocate_floats(self, thrust_n: float, tx: float, ty: float, tz: float) -> tuple[float, ...]:
        """:meth:`allocate` of the wrench given as floats (the flight stack's per-tick path)."""
        return self._fast(thrust_n, tx, ty, tz)

    def allocate_general(self, thrust: float, tx: float, ty: float, tz: float) -> tuple[float, ...]:
        """``allocate`` for any rotor count, in loops over the rotor rows: the reference the
        generated ``_fast`` is tested against, and where it hands over when roll and pitch
        do not fit whole."""
        chk = thrust + tx + ty + tz
        if chk - chk != 0.0:  # NaN or ±inf somewhere
            # Never forward a NaN to the motors: hold the torque-free hover share of nothing.
            self.last_saturated = True
            lo, hi = self._lo, self._hi
            return tuple(max(lo[i], min(hi[i], 0.0)) for i in range(self.n))
        saturated = False
        if thrust < self._t_min:
            thrust, saturated = self._t_min, True
        elif thrust > self._t_max:
            thrust, saturated = self._t_max, True
        # Feasible with full roll/pitch at the requested thrust? (the common case: one pass)
        base = []
        ok = True
        for a_i, rx_i, ry_i, lo_tol, hi_tol in self._rows:
            v = thrust * a_i + (tx * rx_i + ty * ry_i)
            if v < lo_tol or v > hi_tol:
                ok = False
                break
            base.append(v)
        if not ok:
            saturated = True
            a, rx, ry = self._a, self._rx, self._ry
            r = [tx * rx[i] + ty * ry[i] for i in range(self.n)]  # roll/pitch part, per rotor
            thrust, scale = self._fit_roll_pitch(thrust, r)
            if scale < 1.0:
                r = [scale * v for v in r]
            base = [thrust * a[i] + r[i] for i in range(self.n)]
        # Yaw last: the largest share of the requested yaw torque that still fits.
        k = 1.0
        if tz != 0.0:
            for b, (rz_i, lo_i, hi_i) in zip(base, self._yaw_rows):
                d = tz * rz_i
                if d > _EPS:
                    room = hi_i - b
                    if d * k > room:
                        k = room / d if room > 0.0 else 0.0
                elif d < -_EPS:
                    room = lo_i - b  # ≤ 0
                    if d * k < room:
                        k = room / d if room < 0.0 else 0.0
            if k < 1.0:
                saturated = True
        self.last_saturated = saturated
        ktz = k * tz
        out = []
        for b, (rz_i, lo_i, hi_i) in zip(base, self._yaw_rows):
            v = b + ktz * rz_i
            out.append(lo_i if v < lo_i else hi_i if v > hi_i else v)
        return tuple(out)

    def _fast_source_fn(self):
        """``allocate_general`` unrolled for this rotor table with its constants as literals,
        for the common case (roll and pitch fit whole; ≈ 3× cheaper); it hands anything else
        to ``allocate_general``."""
        n = self.n
        L = ["def fast(thrust, tx, ty, tz):",
             "    chk = thrust + tx + ty + tz",
             "    if chk - chk != 0.0:",  # NaN or ±inf somewhere
             "        return general(thrust, tx, ty, tz)",
             "    sat = False",
             f"    if thrust < {self._t_min!r}:",
             f"        thrust = {self._t_min!r}; sat = True",
             f"    elif thrust > {self._t_max!r}:",
             f"        thrust = {self._t_max!r}; sat = True"]
        for i, (a_i, rx_i, ry_i, lo_tol, hi_tol) in enumerate(self._rows):
            L += [f"    b{i} = thrust * {a_i!r} + (tx * {rx_i!r} + ty * {ry_i!r})",
                  f"    if b{i} < {lo_tol!r} or b{i} > {hi_tol!r}:",
                  "        return general(thrust, tx, ty, tz)"]
        L += ["    k = 1.0", "    if tz != 0.0:"]
        for i, (rz_i, lo_i, hi_i) in enumerate(self._yaw_rows):
            L += [f"        d = tz * {rz_i!r}",
                  f"        if d > {_EPS!r}:",
                  f"            room = {hi_i!r} - b{i}",
                  "            if d * k > room:",
                  "                k = room / d if room > 0.0 else 0.0",
                  f"        elif d < {-_EPS!r}:",
                  f"            room = {lo_i!r} - b{i}",
                  "            if d * k < room:",
                  "                k = room / d if room < 0.0 else 0.0"]
        L += ["        if k < 1.0:", "            sat = True",
              "    alloc.last_saturated = sat", "    ktz = k * tz"]
        for i, (rz_i, lo_i, hi_i) in enumerate(self._yaw_rows):
            L += [f"    v{i} = b{i} + ktz * {rz_i!r}",
                  f"    v{i} = {lo_i!r} if v{i} < {lo_i!r} else {hi_i!r} if v{i} > {hi_i!r} else v{i}"]
        L.append("    return (" + ", ".join(f"v{i}" for i in range(n)) + ",)")
        ns: dict = {"alloc": self, "general": self.allocate_general}
        exec(compile("\n".join(L) + "\n", "<quadsitl.control.allocation fast>", "exec"), ns)  # noqa: S102
        return ns["fast"]

    def _fit_roll_pitch(self, thrust: float, r: list[float]) -> tuple[float, float]:
        """Largest roll/pitch scale s ≤ 1 and a thrust T' ≤ ``thrust`` that fit the rotor limits.

        Rotor i fits iff (lo_i − s r_i)/a_i ≤ T' ≤ (hi_i − s r_i)/a_i. A T' exists iff every
        lower bound is below every upper bound (pairs i, j) and below ``thrust`` (no airmode):
        conditions linear in s, so s is a min of ratios.
        """
        a, lo_a, hi_a = self._a, self._lo_a, self._hi_a
        q = [r[i] / a[i] for i in range(self.n)]
        s = 1.0
        for i, j in self._pairs:
            # (lo_i − s r_i)/a_i ≤ (hi_j − s r_j)/a_j  ⇔  s (q_j − q_i) ≤ hi_j/a_j − lo_i/a_i
            c = q[j] - q[i]
            if c > _EPS:
                bound = (hi_a[j] - lo_a[i]) / c
                if bound < s:
                    s = bound
        for i in range(self.n):
            # (lo_i − s r_i)/a_i ≤ thrust  ⇔  −s q_i ≤ thrust − lo_i/a_i
            if q[i] < -_EPS:
                bound = (thrust - lo_a[i]) / (-q[i])
                if bound < s:
                    s = bound
        if s < 0.0:
            s = 0.0
        t_lo = max(lo_a[i] - s * q[i] for i in range(self.n))
        t_hi = min(hi_a[i] - s * q[i] for i in range(self.n))
        t_new = thrust if thrust <= t_hi else t_hi
        if t_new < t_lo:
            t_new = t_lo
        return t_new, s


def _allocator_for(model: VehicleModel) -> Allocator:
    alloc = _CACHE.get(id(model))
    if alloc is None or alloc.model is not model:
        alloc = Allocator(model)
        if len(_CACHE) > 64:
            _CACHE.clear()
        _CACHE[id(model)] = alloc
    return alloc


# Keyed by id() with an identity check: hashing a frozen model per call costs more than the mix.
_CACHE: dict[int, Allocator] = {}


def allocate(model: VehicleModel, wrench: WrenchCommand) -> tuple[float, ...]:
    """Rotor thrusts for ``wrench`` (clipped to limits; yaw torque sacrificed first)."""
    return _allocator_for(model).allocate(wrench)


def wrench_from_thrusts(model: VehicleModel, thrusts: tuple[float, ...]) -> WrenchCommand:
    """The wrench the rotor thrusts produce according to the model's geometry."""
    return _allocator_for(model).wrench_from_thrusts(thrusts)
