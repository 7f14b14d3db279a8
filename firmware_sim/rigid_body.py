"""The 13-state rigid body of the quadrotor, integrated by RK4 in plain Python floats.

State ``(pn, pe, pd, vn, ve, vd, qw, qx, qy, qz, wx, wy, wz)``: position and velocity in
world NED (m, m/s), attitude ``q_ned_frd`` (scalar first), body rates FRD (rad/s).

Equations (Newton–Euler, body forces held constant over a step):

- ``ṗ = v``
- ``m v̇ = R(q) (F_drag + (0, 0, −T)) + m (0, 0, g)``, with the body drag on the air-relative
  velocity ``u = R(q)ᵀ (v − wind)``: ``F_drag,i = −(c_lin,i + c_quad,i |u_i|) u_i`` — wind acts
  only through drag.
- ``q̇ = ½ q ⊗ (0, ω)``
- ``J ω̇ = τ − ω × J ω − c_ang ∘ ω`` with the full inertia tensor ``J``.

RK4 at a fixed step; the quaternion is renormalised after each step. The kernel is plain
Python floats: one RK4 step is four derivative evaluations of ~120 flops, generated as
straight-line code (see ``make_rk4``), ≈ 5.5 µs on this machine; numpy on 3-vectors costs
10–20× more (STYLE.md). The source depends only on the airframe's structure (drag or not,
diagonal inertia or not, which coefficients are zero); its constants (1/m, g, J, J⁻¹, drag)
are the kernels' last argument, built once at set-up (a tuple of floats for the Python
kernels, a float64 array for the compiled ones), the same doubles the literals of a
per-airframe source would be, in the same operations (same bits). The same
generated function is then compiled with numba where it is installed (≈ 0.65 µs per step,
equal to the Python kernel to the last bit or two; ≈ 1 s to compile, once per structure,
cached on disk across processes), so a campaign's sampled vehicles share one compile;
``jit=False`` or an absent numba keeps the Python kernel. The
readable numpy form lives in ``tests/firmware_sim/test_rigid_body.py`` as the reference both
kernels are checked against, for every branch of the generator.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np

from firmware_sim.rotations import Mat3, Vec3

try:  # a compiled kernel where numba is available; the Python kernel otherwise
    import numba
except ImportError:  # pragma: no cover - numba is a declared dependency
    numba = None  # type: ignore[assignment]  # the module or None, tested where used

# Compiled kernels by generated source: one compilation per airframe and process.
_JIT_KERNELS: dict[str, dict[str, Callable]] = {}

State = tuple[float, ...]  # 13 floats, order as in the module docstring

# A generated kernel's constants: a tuple of floats (Python kernels) or a float64
# array (compiled ones); see ``_kernels``
Constants = tuple[float, ...] | np.ndarray

# (state, thrust_n, tx, ty, tz, wind_n, wind_e, wind_d, dt_s) -> state
StepFn = Callable[[State, float, float, float, float, float, float, float, float], State]


def make_state(pos_ned_m: Vec3 = (0.0, 0.0, 0.0), vel_ned_m_s: Vec3 = (0.0, 0.0, 0.0),
               q_ned_frd: tuple[float, float, float, float] = (1.0, 0.0, 0.0, 0.0),
               rate_frd_rad_s: Vec3 = (0.0, 0.0, 0.0)) -> State:
    return tuple(float(x) for x in (*pos_ned_m, *vel_ned_m_s, *q_ned_frd, *rate_frd_rad_s))


class KernelConstants:
    """A generated kernel's constants as its source names them (``k_…``), in order of first
    use: the source depends only on which terms are present, the values travel as one
    argument the kernel unpacks (tuple or float64 array, see ``_kernels``) (the same doubles literals would be: the same bits). Used
    for the body here and the rotor table (``firmware_sim.rotors``)."""

    def __init__(self) -> None:
        self.names: list[str] = []
        self.values: list[float] = []

    def __call__(self, name: str, value: float) -> str:
        name = "k_" + name
        if name not in self.names:
            self.names.append(name)
            self.values.append(float(value))
        return name

    def unpack_line(self, arg: str) -> str:
        """``k_a, k_b, … = arg``, the first line of a kernel's body."""
        return "    " + ", ".join(self.names) + ("," if len(self.names) == 1 else "") + f" = {arg}"


def _lin(terms: list[tuple[float, str, str]], k: KernelConstants) -> str:
    """``c1*x1 + c2*x2 ...`` as source for terms ``(c, name, x)``, dropping zero coefficients
    (exact: they add 0.0) and multiplications by one: which are dropped is the structure."""
    parts = []
    for c, name, x in terms:
        if c == 0.0:
            continue
        parts.append(x if c == 1.0 else f"{k(name, c)} * {x}")
    return " + ".join(parts) if parts else "0.0"


def _stage_source(k: int, v: tuple[str, ...], c: dict, K: KernelConstants) -> list[str]:
    """Source lines of one derivative evaluation; inputs are the names ``v`` of
    (vn, ve, vd, qw, qx, qy, qz, wx, wy, wz); outputs ``a{k}n a{k}e a{k}d`` (accel NED),
    ``d{k}w..d{k}z`` (2 q̇ = q ⊗ (0, ω): the ½ is folded into the step sizes),
    ``e{k}x..e{k}z`` (ω̇). Per-step constants come from the preamble of ``_rk4_source``:
    ``ft = −T/m``, ``tix..tiz = J⁻¹ τ``; the airframe's constants are named by ``K``."""
    vn, ve, vd, qw, qx, qy, qz, wx, wy, wz = v
    L = _attitude_lines(qw, qx, qy, qz)
    g = K("g", c["g"])
    if c["drag"]:
        L += _drag_lines(vn, ve, vd, c, K)
        L += [
            "fz += ft",
            f"a{k}n = r00 * fx + r01 * fy + r02 * fz",
            f"a{k}e = r10 * fx + r11 * fy + r12 * fz",
            f"a{k}d = r20 * fx + r21 * fy + r22 * fz + {g}",
        ]
    else:  # no drag: only the thrust, along body z
        L.append(f"a{k}n = r02 * ft; a{k}e = r12 * ft; a{k}d = r22 * ft + {g}")
    J, Ji, ca = c["J"], c["Ji"], c["ca"]
    w = (wx, wy, wz)
    if c["diagonal"]:
        # J ω̇ = τ − ω × J ω − c_a ω with J diagonal: ω̇x = τx/Jx + (Jy − Jz)/Jx ωy ωz − c_ax/Jx ωx …
        for i, (ax, (a, b)) in enumerate(zip("xyz", ((1, 2), (2, 0), (0, 1)))):
            kgyr = (J[a][a] - J[b][b]) / J[i][i]
            terms = [f"ti{ax}"]
            if kgyr:
                terms.append(f"{K(f'gyr{ax}', kgyr)} * {w[a]} * {w[b]}")
            if ca[i]:
                terms.append(f"{K(f'damp{ax}', -ca[i] / J[i][i])} * {w[i]}")
            L.append(f"e{k}{ax} = " + " + ".join(terms))
    else:
        for i, hv in enumerate(("hx", "hy", "hz")):
            L.append(f"{hv} = " + _lin([(J[i][j], f"j{i}{j}", w[j]) for j in range(3)], K))
        L += [
            f"mx = ({wz} * hy - {wy} * hz)" + (f" - {K('ca0', ca[0])} * {wx}" if ca[0] else ""),
            f"my = ({wx} * hz - {wz} * hx)" + (f" - {K('ca1', ca[1])} * {wy}" if ca[1] else ""),
            f"mz = ({wy} * hx - {wx} * hy)" + (f" - {K('ca2', ca[2])} * {wz}" if ca[2] else ""),
        ]
        for i, ax in enumerate("xyz"):
            L.append(f"e{k}{ax} = ti{ax} + "
                     + _lin([(Ji[i][j], f"ji{i}{j}", m) for j, m in enumerate(("mx", "my", "mz"))], K))
    L += [
        f"d{k}w = -{qx} * {wx} - {qy} * {wy} - {qz} * {wz}",
        f"d{k}x = {qw} * {wx} + {qy} * {wz} - {qz} * {wy}",
        f"d{k}y = {qw} * {wy} - {qx} * {wz} + {qz} * {wx}",
        f"d{k}z = {qw} * {wz} + {qx} * {wy} - {qy} * {wx}",
    ]
    return L


def _attitude_lines(qw: str, qx: str, qy: str, qz: str) -> list[str]:
    """Quaternion products and the third column (r02, r12, r22) of R(q), from names."""
    return [
        f"xx = {qx} * {qx}; yy = {qy} * {qy}; zz = {qz} * {qz}",
        f"xy = {qx} * {qy}; xz = {qx} * {qz}; yz = {qy} * {qz}",
        f"wxq = {qw} * {qx}; wyq = {qw} * {qy}; wzq = {qw} * {qz}",
        "r02 = 2.0 * (xz + wyq); r12 = 2.0 * (yz - wxq); r22 = 1.0 - 2.0 * (xx + yy)",
    ]


def _drag_lines(vn: str, ve: str, vd: str, c: dict, K: KernelConstants) -> list[str]:
    """After ``_attitude_lines``: the rest of R, the air-relative velocity in FRD
    ``b = Rᵀ (v − wind)`` and the drag per unit mass ``fx, fy, fz`` along the body axes."""
    L = [
        "r00 = 1.0 - 2.0 * (yy + zz); r01 = 2.0 * (xy - wzq)",
        "r10 = 2.0 * (xy + wzq); r11 = 1.0 - 2.0 * (xx + zz)",
        "r20 = 2.0 * (xz - wyq); r21 = 2.0 * (yz + wxq)",
        f"ux = {vn} - wn; uy = {ve} - we; uz = {vd} - wd",
        "bx = r00 * ux + r10 * uy + r20 * uz",
        "by = r01 * ux + r11 * uy + r21 * uz",
        "bz = r02 * ux + r12 * uy + r22 * uz",
    ]
    for i, (ax, bv) in enumerate(zip("xyz", ("bx", "by", "bz"))):
        cl, cq = c["cl"][i] * c["inv_m"], c["cq"][i] * c["inv_m"]
        if not (cl or cq):
            L.append(f"f{ax} = 0.0")
            continue
        damp = K(f"cl{ax}", cl)
        if cq != 0.0:
            damp = f"({damp} + {K(f'cq{ax}', cq)} * abs({bv}))"
        L.append(f"f{ax} = -{damp} * {bv}")
    return L


def _body_source(c: dict) -> tuple[str, tuple[float, ...]]:
    """``rk4_step`` and ``specific_force`` for the airframe ``c``: the source, which depends
    only on its structure (drag or not, diagonal inertia or not, which coefficients are zero
    or one), and the constants both take as their last argument ``k``."""
    K = KernelConstants()
    rk4, sf = _rk4_source(c, K), _specific_force_source(c, K)
    unpack = K.unpack_line("k")
    src = "\n\n".join("\n".join((f[0], unpack, *f[1:])) for f in (rk4, sf))
    return src, tuple(K.values)


def _rk4_source(c: dict, K: KernelConstants) -> list[str]:
    """``rk4_step``'s lines but the constants' unpacking (see :func:`_body_source`)."""
    state = ("vn", "ve", "vd", "qw", "qx", "qy", "qz", "wx", "wy", "wz")
    Ji = c["Ji"]
    L = ["def rk4_step(s, thrust, tx, ty, tz, wn, we, wd, dt, k):",
         "    pn, pe, pd, vn, ve, vd, qw, qx, qy, qz, wx, wy, wz = s",
         # constant over the step: thrust per unit mass, J⁻¹ τ, and the step sizes
         # (quaternion rates are carried doubled, hence the quarter steps)
         f"    ft = -thrust * {K('inv_m', c['inv_m'])}",
         *(f"    ti{ax} = " + _lin([(Ji[i][j], f"ji{i}{j}", t) for j, t in enumerate(("tx", "ty", "tz"))], K)
           for i, ax in enumerate("xyz")),
         "    h = 0.5 * dt; hq = 0.25 * dt; dq = 0.5 * dt"]
    body: list[str] = []
    inputs: tuple[str, ...] = state
    for k, step, qstep in ((1, "h", "hq"), (2, "h", "hq"), (3, "dt", "dq"), (4, None, None)):
        body += _stage_source(k, inputs, c, K)
        if step is None:
            break
        nxt = tuple(f"{n}_{k + 1}" for n in state)
        outs = (f"a{k}n", f"a{k}e", f"a{k}d", f"d{k}w", f"d{k}x", f"d{k}y", f"d{k}z",
                f"e{k}x", f"e{k}y", f"e{k}z")
        body += [f"{n} = {x} + {qstep if n.startswith('q') else step} * {o}"
                 for n, x, o in zip(nxt, state, outs)]
        inputs = nxt
    L += ["    " + line for line in body]
    L.append("    s6 = dt / 6.0; s12 = dt / 12.0")
    L += [f"    q{a}_ = q{a} + s12 * (d1{a} + 2.0 * (d2{a} + d3{a}) + d4{a})" for a in "wxyz"]
    L += ["    inv = 1.0 / (qw_ * qw_ + qx_ * qx_ + qy_ * qy_ + qz_ * qz_) ** 0.5",
          "    return (",
          "        pn + s6 * (vn + 2.0 * (vn_2 + vn_3) + vn_4),",
          "        pe + s6 * (ve + 2.0 * (ve_2 + ve_3) + ve_4),",
          "        pd + s6 * (vd + 2.0 * (vd_2 + vd_3) + vd_4),",
          "        vn + s6 * (a1n + 2.0 * (a2n + a3n) + a4n),",
          "        ve + s6 * (a1e + 2.0 * (a2e + a3e) + a4e),",
          "        vd + s6 * (a1d + 2.0 * (a2d + a3d) + a4d),",
          "        qw_ * inv, qx_ * inv, qy_ * inv, qz_ * inv,",
          "        wx + s6 * (e1x + 2.0 * (e2x + e3x) + e4x),",
          "        wy + s6 * (e1y + 2.0 * (e2y + e3y) + e4y),",
          "        wz + s6 * (e1z + 2.0 * (e2z + e3z) + e4z),",
          "    )", ""]
    return L


def make_rk4(mass_kg: float, inertia_kg_m2: Mat3, gravity_m_s2: float,
             drag_linear_frd: Vec3 = (0.0, 0.0, 0.0), drag_quadratic_frd: Vec3 = (0.0, 0.0, 0.0),
             drag_angular_frd: Vec3 = (0.0, 0.0, 0.0), *,
             jit: bool = True) -> tuple[StepFn, Callable]:
    """Build the RK4 step and the body specific-force function for one airframe.

    The step is generated as straight-line source with its zero terms left out (a diagonal
    inertia skips the products of inertia, a drag-free body skips the air-velocity
    rotation): no inner calls, no tuples between stages: about 25 % cheaper than the same
    arithmetic as a derivative function called four times (7.8 → 6.0 µs per step measured
    here). The airframe's constants are the kernels' last argument (:func:`make_physics`);
    the two functions returned have them bound. ``rk4_source`` and ``constants`` on the
    returned step hold the generated text and the constants.

    Returns ``(rk4_step, specific_force)``; ``specific_force(state, thrust_n, wn, we, wd)`` is
    what an ideal accelerometer reads in free flight, ``(F_drag + (0, 0, −T)) / m`` in FRD.
    """
    c = _airframe(mass_kg, inertia_kg_m2, gravity_m_s2, drag_linear_frd, drag_quadratic_frd,
                  drag_angular_frd)
    src, constants = _body_source(c)
    kernels, k, _ = _kernels(src, ("rk4_step", "specific_force"), jit, constants)
    rk4, sf = kernels["rk4_step"], kernels["specific_force"]

    def rk4_step(s: State, thrust: float, tx: float, ty: float, tz: float,
                 wn: float, we: float, wd: float, dt: float) -> State:
        return rk4(s, thrust, tx, ty, tz, wn, we, wd, dt, k)

    def specific_force(s: State, thrust: float, wn: float, we: float, wd: float) -> Vec3:
        return sf(s, thrust, wn, we, wd, k)

    rk4_step.rk4_source = src  # type: ignore[attr-defined]
    rk4_step.constants = constants  # type: ignore[attr-defined]
    return rk4_step, specific_force


def make_physics(mass_kg: float, inertia_kg_m2: Mat3, gravity_m_s2: float,
                 drag_linear_frd: Vec3, drag_quadratic_frd: Vec3, drag_angular_frd: Vec3,
                 rotor_source: str, rotor_constants: tuple[float, ...], *,
                 jit: bool = True) -> tuple[dict[str, Callable], Constants, Constants]:
    """:func:`make_rk4`'s kernels and the rotor table's ``rotor_step`` (``rotor_source``,
    from ``firmware_sim.rotors.RotorBank.kernel_source``) in one generated module, with the
    step the simulator flies while airborne as one call::

        physics_step(s, rotor_state, rotor_loss, cmd_n, wn, we, wd, dt, k, kr)
            -> (s', rotor_state', thrust_n, specific_force_frd)

    the motors, the RK4 and the accelerometer's truth at the step's end: exactly the three
    kernels called in turn (the same operations, so the same bits), without the interpreter
    between them. ``k`` is the airframe's constants, ``kr`` the rotor table's
    (``RotorBank.kernel_constants``): the source depends only on the airframe's structure,
    so one compile (and one disk-cache entry) serves every airframe of that structure, a
    campaign's sampled vehicles among them.

    Returns the kernels by name (``physics_step``; ``rotor_step(state, loss, cmd_n, kr)``;
    ``rk4_step(s, thrust, tx, ty, tz, wn, we, wd, dt, k)``;
    ``specific_force(s, thrust, wn, we, wd, k)``), then ``k`` and ``kr`` in the form these
    kernels take (see :func:`_kernels`): the caller holds them and passes them on each call.
    """
    c = _airframe(mass_kg, inertia_kg_m2, gravity_m_s2, drag_linear_frd, drag_quadratic_frd,
                  drag_angular_frd)
    body, k = _body_source(c)
    src = "\n\n".join((body, rotor_source, _PHYSICS_STEP))
    names = ("rotor_step", "rk4_step", "specific_force", "physics_step")
    return _kernels(src, names, jit, k, rotor_constants)


_PHYSICS_STEP = """def physics_step(s, rotor_state, rotor_loss, cmd_n, wn, we, wd, dt, k, kr):
    rotor_state, thrust, tx, ty, tz = rotor_step(rotor_state, rotor_loss, cmd_n, kr)
    s = rk4_step(s, thrust, tx, ty, tz, wn, we, wd, dt, k)
    return s, rotor_state, thrust, specific_force(s, thrust, wn, we, wd, k)
"""


def _airframe(mass_kg: float, inertia_kg_m2: Mat3, gravity_m_s2: float, drag_linear_frd: Vec3,
              drag_quadratic_frd: Vec3, drag_angular_frd: Vec3) -> dict:
    """The airframe's constants as the source generators read them."""
    c = {
        "inv_m": 1.0 / float(mass_kg),
        "g": float(gravity_m_s2),
        "J": [[float(x) for x in row] for row in inertia_kg_m2],
        "Ji": np.linalg.inv(np.array(inertia_kg_m2, dtype=float)).tolist(),
        "cl": [float(x) for x in drag_linear_frd],
        "cq": [float(x) for x in drag_quadratic_frd],
        "ca": [float(x) for x in drag_angular_frd],
    }
    c["drag"] = any(c["cl"]) or any(c["cq"])
    c["diagonal"] = all(c["J"][i][j] == 0.0 for i in range(3) for j in range(3) if i != j)
    return c


def _kernels(src: str, names: tuple[str, ...], jit: bool, k: tuple[float, ...],
             kr: tuple[float, ...] = ()) -> tuple[dict[str, Callable], Constants, Constants]:
    """The functions ``names`` of the generated ``src`` and the constants ``k`` (the body's)
    and ``kr`` (the rotor table's) as they take them: compiled (:func:`_compiled`) when
    ``jit`` and numba is installed, the constants then float64 arrays (numba
    unboxes a tuple of 40 floats in ≈ 0.8 µs per call, an array in ≈ 0.1 µs); else the
    Python functions on the tuples (array items would be numpy scalars there).
    ``rk4_source`` on ``rk4_step`` holds ``src``."""
    ns: dict = {}
    exec(compile(src, "<firmware_sim.rigid_body rk4>", "exec"), ns)  # noqa: S102 - our own text
    kernels = {name: ns[name] for name in names}
    kernels["rk4_step"].rk4_source = src
    if not (jit and numba is not None):
        return kernels, k, kr
    ka, kra = constants_array(k), constants_array(kr)
    return _compiled(src, names, kernels, ka, kra), ka, kra


def constants_array(values: tuple[float, ...]) -> np.ndarray:
    """Constants as a compiled kernel takes them: a float64 array, one type, so one
    signature whoever builds it (writable: numba unboxes a read-only one ≈ 60 ns slower)."""
    return np.array(values, dtype=np.float64)


def _specific_force_source(c: dict, K: KernelConstants) -> list[str]:
    """``specific_force(state, thrust_n, wind_n, wind_e, wind_d, k)``: what an ideal
    accelerometer reads in free flight, ``(F_drag + (0, 0, −T)) / m`` in FRD, the drag on the
    air-relative velocity in FRD exactly as the derivative of ``_stage_source`` computes it.
    Generated beside the step and compiled with it: the IMU asks for it on every raw sample.
    Its lines but the constants' unpacking (see :func:`_body_source`)."""
    ft = f"-thrust * {K('inv_m', c['inv_m'])}"
    head = "def specific_force(s, thrust, wn, we, wd, k):"
    if not c["drag"]:
        return [head, f"    return (0.0, 0.0, {ft})", ""]
    body = ["qw = s[6]; qx = s[7]; qy = s[8]; qz = s[9]",
            *_attitude_lines("qw", "qx", "qy", "qz"),
            *_drag_lines("s[3]", "s[4]", "s[5]", c, K),
            f"return (fx, fy, fz + {ft})"]
    return [head, *("    " + x for x in body), ""]


def _compiled(src: str, names: tuple[str, ...], python: dict[str, Callable],
              k: np.ndarray, kr: np.ndarray) -> dict[str, Callable]:
    """The numba-compiled functions ``names`` of ``src``, compiled once per process and
    cached on disk.

    The generated source is written to a module in the kernel cache directory
    (``$QUADSITL_KERNEL_CACHE``, else ``~/.cache/quadsitl/kernels``) so that numba's own
    on-disk cache applies: the first process compiles (≈ 1 s), later ones load. It is
    compiled here, at set-up, so no flight pays for it. Any failure to use the cache falls
    back to compiling in memory.
    """
    kernels = _JIT_KERNELS.get(src)
    if kernels is None:
        kernels = _cached_kernel(src, names, k, kr)
        if kernels is None:
            # in memory: each function's globals are the exec namespace, so the jitted
            # callees replace the Python ones there before their callers compile
            ns = python[names[0]].__globals__
            kernels = {}
            for name in names:
                kernels[name] = ns[name] = numba.njit(python[name])
            _warm(kernels, k, kr)
        _JIT_KERNELS[src] = kernels
    return kernels


def _warm(kernels: dict[str, Callable], k: np.ndarray, kr: np.ndarray) -> None:
    """Compile (or load) each kernel's one signature now: 13 floats, then floats (and the
    rotor tuples of the physics step), then the constants (their count is the structure's)."""
    s = (0.0,) * 6 + (1.0, 0.0, 0.0, 0.0) + (0.0,) * 3
    kernels["rk4_step"](s, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.001, k)
    kernels["specific_force"](s, 0.0, 0.0, 0.0, 0.0, k)
    if "physics_step" in kernels:
        n = _rotor_count(kernels)
        th = (0.0,) * n
        kernels["rotor_step"](th, (1.0,) * n, th, kr)
        kernels["physics_step"](s, th, (1.0,) * n, th, 0.0, 0.0, 0.0, 0.001, k, kr)


def _rotor_count(kernels: dict[str, Callable]) -> int:
    """How many rotors the generated ``rotor_step`` unpacks (its ``th0 … thN`` names)."""
    step: Any = kernels["rotor_step"]  # numba's dispatcher keeps the Python function
    names = step.py_func.__code__.co_varnames
    return sum(1 for v in names if v.startswith("th") and v[2:].isdigit())


def _cached_kernel(src: str, names: tuple[str, ...], k: np.ndarray,
                  kr: np.ndarray | None = None) -> dict[str, Callable] | None:
    import hashlib
    import importlib.util
    import os
    import sys
    from pathlib import Path

    root = os.environ.get("QUADSITL_KERNEL_CACHE") or Path.home() / ".cache" / "quadsitl" / "kernels"
    name = "rk4_" + hashlib.sha256(src.encode()).hexdigest()[:20]
    path = Path(root) / f"{name}.py"
    try:
        if not path.exists() or path.read_text() != src:
            path.parent.mkdir(parents=True, exist_ok=True)
            tmp = path.with_suffix(f".{os.getpid()}.tmp")
            tmp.write_text(src)
            os.replace(tmp, path)  # atomic: concurrent processes never see half a file
        mod_name = f"quadsitl_kernel_{name}"
        module = sys.modules.get(mod_name)
        if module is None:
            spec = importlib.util.spec_from_file_location(mod_name, path)
            if spec is None or spec.loader is None:
                raise ImportError(f"cannot load the kernel module {path}")
            module = importlib.util.module_from_spec(spec)
            spec.loader.exec_module(module)
            sys.modules[mod_name] = module  # numba's cache re-imports the module by name
        kernels = {}
        for fn in names:  # callees first: the module's globals become the jitted kernels
            kernel = getattr(module, fn)
            if not hasattr(kernel, "py_func"):  # (not yet jitted in this process)
                kernel = numba.njit(cache=True)(kernel)
                setattr(module, fn, kernel)
            kernels[fn] = kernel
        _warm(kernels, k, constants_array(()) if kr is None else kr)
        return kernels
    except Exception:  # noqa: BLE001 - an unwritable home or a numba cache error: compile in memory
        return None
