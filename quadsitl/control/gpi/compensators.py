"""The GPI compensator bank, one step per tick: eq. 51 per translational axis (or the
injected loop of ``Derivatives.ESTIMATED``), the yaw block of Fig. 2, and their
saturation-aware update (``AntiWindup``). The gains come from ``design.py``; the controller
(``controller.py``) computes the errors, inverts N and applies the limits.

States per axis x, y, z, ψ (frame P): the δ-form compensator states; with ``derivatives:
estimated`` the x, y, z states are the single integral of e (the GPI's disturbance
reconstructor) and only ψ keeps a compensator.
"""

from __future__ import annotations

from collections.abc import Callable

from quadsitl.control.gpi.config import AntiWindup, Derivatives, GpiConfig
from quadsitl.control.gpi.design import DiscreteCompensator, anti_windup_gain, design_axis, design_injected


def compensator_kernels(c: DiscreteCompensator) -> tuple[Callable, Callable]:
    """``(output(x, e), advance(x, e, dt))`` of ``c``: v = C x + D e and the δ-form update
    x⁺ = x + T (A x + B e), as straight-line code with the coefficients as literals.

    As loops over their rows the four compensators cost ≈ 2.6 µs more per step (20.5 →
    17.9 µs, bench/bench_gpi.py's step cost); each sum here runs left to right from 0.0, as
    such a loop would, so the results are the same bits (a test compares them).
    """
    n = len(c.b)

    def dot(row: tuple[float, ...]) -> str:
        return "0.0" + "".join(f" + {a!r} * x[{j}]" for j, a in enumerate(row))

    out = f"def output(x, e):\n    return {dot(c.c)} + {c.d!r} * e\n"
    rows = ", ".join(f"x[{i}] + dt * ({dot(c.a[i])} + {c.b[i]!r} * e)" for i in range(n))
    adv = f"def advance(x, e, dt):\n    return [{rows}]\n"
    ns: dict = {}
    exec(compile(out + adv, "<quadsitl.control.gpi compensator>", "exec"), ns)  # noqa: S102 - our own text
    return ns["output"], ns["advance"]


class CompensatorBank:
    def __init__(self, cfg: GpiConfig, dt_s: float, path: str) -> None:
        self.dt = dt_s
        self.aw = cfg.anti_windup
        # estimated-state injection (Derivatives.ESTIMATED): x, y, z are state feedback on
        # (∫e, e, ė, ë, e⃛) and only yaw keeps a compensator
        self.injected = None
        yaw = design_axis(cfg.yaw, 3, dt_s, cfg.discretisation, f"{path}.yaw")
        if cfg.derivatives is Derivatives.ESTIMATED:
            self.injected = (
                design_injected(cfg.x, dt_s, f"{path}.x"),
                design_injected(cfg.y, dt_s, f"{path}.y"),
                design_injected(cfg.z, dt_s, f"{path}.z", thrust_mean=True),
            )
            self.comps: tuple[DiscreteCompensator, ...] = (yaw,)
        else:
            self.comps = (
                design_axis(cfg.x, 7, dt_s, cfg.discretisation, f"{path}.x"),
                design_axis(cfg.y, 7, dt_s, cfg.discretisation, f"{path}.y"),
                design_axis(cfg.z, 7, dt_s, cfg.discretisation, f"{path}.z", thrust_mean=True),
                yaw,
            )
        # compensator states per axis x, y, z, ψ (injected: the integral of e, then ψ's)
        self._xc_len = (1, 1, 1, len(yaw.b)) if self.injected else tuple(len(c.b) for c in self.comps)
        kernels = [compensator_kernels(c) for c in self.comps]
        self._out = tuple(k[0] for k in kernels)
        self._adv = tuple(k[1] for k in kernels)
        self._out_psi, self._adv_psi = kernels[-1]
        self.aw_gain = () if self.injected else tuple(anti_windup_gain(c, cfg.anti_windup_rad_s) for c in self.comps[:3])
        self.reset()

    def reset(self) -> None:
        """States zero. At engagement the governor has just anchored the reference on the
        vehicle, so the error is zero, and a compensator that has always seen zero error is in
        its steady state: the consistent initial condition. (A state chosen to cancel B instead
        excites the compensator's own modes: a transient that, at 8 rad/s, the limits cannot
        follow.)"""
        self.xc: list[list[float]] = [[0.0] * n for n in self._xc_len]

    def snap(self, snap_p: list[float] | tuple[float, ...], e: tuple[float, float, float]) -> list[float]:
        """Υ = y*⁽⁴⁾ − (C x + D e) per axis (eq. 51)."""
        out, xc = self._out, self.xc
        return [snap_p[i] - out[i](xc[i], e[i]) for i in range(3)]

    def injected_snap(self, ff: tuple[float, ...], e: tuple[float, ...], ev: tuple[float, ...],
                      ea: tuple[float, ...], ej: tuple[float, ...]) -> list[float]:
        """Υ = ff − (k₋₁ ∫e + k₀ e + k₁ ė + k₂ ë + k₃ e⃛) per axis (``Derivatives.ESTIMATED``)."""
        out = []
        for i in range(3):
            k = self.injected[i].k  # type: ignore[index]
            out.append(ff[i] - (k[0] * self.xc[i][0] + k[1] * e[i] + k[2] * ev[i] + k[3] * ea[i] + k[4] * ej[i]))
        return out

    def yaw(self, ddpsi_ref_p: float, e_psi: float) -> float:
        """τψ = ψ̈* − C_ψ(s) e_ψ (Fig. 2)."""
        return ddpsi_ref_p - self._out_psi(self.xc[3], e_psi)

    def update(self, e: tuple[float, float, float], e_psi: float, snap_p: list[float] | tuple[float, ...],
               v: list[float], sat_u: bool, sat_xy: bool, hold_xy: bool,
               applied: Callable[[], tuple[float, float, float]]) -> None:
        """Advance the states by one period, saturation-aware (see AntiWindup). ``applied()``:
        the snap Υ the clipped inputs really give, N (ü, τθ, τφ) + B, asked for only while a
        limit acts; ``hold_xy``: the injected x, y integrals stop (on the ground)."""
        dt, xc, adv = self.dt, self.xc, self._adv
        if self.injected is not None:
            # the integral stops while a limit acts (the damping is in the measured states)
            for i in range(3):
                if not (sat_u or (i < 2 and (sat_xy or hold_xy))):
                    xc[i] = [xc[i][0] + dt * e[i]]
        elif (sat_u or sat_xy) and self.aw is AntiWindup.OBSERVER:
            # the compensator output that corresponds to the applied snap: w_applied = y*⁽⁴⁾ − Υ_applied
            ups = applied()
            for i in range(3):
                corr = (snap_p[i] - ups[i]) - (snap_p[i] - v[i])  # w_applied − w
                x = adv[i](xc[i], e[i], dt)
                lg = self.aw_gain[i]
                xc[i] = [x[j] + dt * lg[j] * corr for j in range(len(x))]
        else:
            for i in range(3):
                if self.aw is AntiWindup.FREEZE and (sat_u or (sat_xy and i < 2)):
                    continue
                xc[i] = adv[i](xc[i], e[i], dt)
        xc[3] = self._adv_psi(xc[3], e_psi, dt)
