"""Wind: steady, discrete (1 − cos) gusts and Dryden turbulence, in world NED (m/s).

``wind_ned(t) = steady + Σ gusts(t) + turbulence(t)``. The vehicle feels it only through drag
(``rigid_body``: drag acts on the air-relative velocity).

- Gust (discrete "1 − cos", as MIL-F-8785C / MIL-HDBK-1797 shape it): for
  ``start ≤ t ≤ start + duration``, ``w(t) = peak · ½ (1 − cos(2π (t − start) / duration))``.
- Dryden turbulence (MIL-F-8785C forms, frozen-field with a reference airspeed ``V``, since a
  hovering vehicle has no airspeed of its own): north through the longitudinal form
  ``H_u(s) ∝ 1 / (1 + (L/V) s)``, east and down through the lateral/vertical form
  ``H_v(s) ∝ (1 + √3 (L/V) s) / (1 + (L/V) s)²``. Each is discretised (zero-order hold) at
  ``update_hz`` once at set-up and its gain scaled so the stationary standard deviation is
  exactly the configured intensity; the filter starts in its stationary distribution. The
  loop itself runs on plain floats, and the wind is held between updates.

Seeded: the turbulence draws from the one ``numpy.random.Generator`` it is given.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import numpy as np

from firmware_sim.noise import NormalStream
from firmware_sim.rotations import Vec3

ZERO3: Vec3 = (0.0, 0.0, 0.0)


@dataclass(frozen=True, slots=True, kw_only=True)
class GustConfig:
    start_s: float
    duration_s: float
    peak_ned_m_s: Vec3

    def __post_init__(self) -> None:
        if not self.start_s >= 0.0:
            raise ValueError("start_s: must be >= 0")
        if not self.duration_s > 0.0:
            raise ValueError("duration_s: must be > 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class DrydenConfig:
    intensity_m_s: float  # 1-σ of the horizontal components
    length_scale_m: float = 100.0
    vertical_intensity_m_s: float | None = None  # None: same as horizontal
    vertical_length_scale_m: float | None = None  # None: same as horizontal
    airspeed_m_s: float = 5.0  # reference speed of the frozen field
    update_hz: float = 100.0

    def __post_init__(self) -> None:
        if not self.intensity_m_s >= 0.0:
            raise ValueError("intensity_m_s: must be >= 0")
        for name in ("length_scale_m", "airspeed_m_s", "update_hz"):
            if not getattr(self, name) > 0.0:
                raise ValueError(f"{name}: must be > 0")
        if self.vertical_intensity_m_s is not None and not self.vertical_intensity_m_s >= 0.0:
            raise ValueError("vertical_intensity_m_s: must be >= 0")
        if self.vertical_length_scale_m is not None and not self.vertical_length_scale_m > 0.0:
            raise ValueError("vertical_length_scale_m: must be > 0")


@dataclass(frozen=True, slots=True, kw_only=True)
class WindConfig:
    steady_ned_m_s: Vec3 = ZERO3
    gusts: tuple[GustConfig, ...] = field(default=())
    dryden: DrydenConfig | None = None


class _Shaper:
    """One turbulence axis: discrete state space x⁺ = A x + B n, y = C x + D n (plain floats)."""

    __slots__ = ("order", "a00", "a01", "a10", "a11", "b0", "b1", "c0", "c1", "d", "x0", "x1")

    def __init__(self, num: list[float], den: list[float], dt_s: float, sigma: float,
                 rng: np.random.Generator) -> None:
        from scipy.linalg import solve_discrete_lyapunov
        from scipy.signal import cont2discrete, tf2ss

        a, b, c, d = tf2ss(num, den)
        ad, bd, cd, dd, _ = cont2discrete((a, b, c, d), dt_s, method="zoh")
        p = solve_discrete_lyapunov(ad, bd @ bd.T)
        var = float((cd @ p @ cd.T)[0, 0] + dd[0, 0] ** 2)
        k = sigma / math.sqrt(var) if var > 0.0 and sigma > 0.0 else 0.0
        self.order = len(ad)
        if self.order not in (1, 2):
            raise ValueError("turbulence shaping filters are first or second order")
        # start from the stationary distribution, so statistics hold from t = 0
        chol = np.linalg.cholesky(p + 1e-15 * np.eye(self.order))
        x = (chol @ rng.standard_normal(self.order)).tolist() + [0.0]
        A = np.zeros((2, 2))
        A[: self.order, : self.order] = ad
        B, C = np.zeros(2), np.zeros(2)
        B[: self.order], C[: self.order] = bd[:, 0], cd[0] * k
        (self.a00, self.a01), (self.a10, self.a11) = A.tolist()
        self.b0, self.b1 = B.tolist()
        self.c0, self.c1 = C.tolist()
        self.d = float(dd[0, 0]) * k
        self.x0, self.x1 = x[0], x[1]

    def step(self, n: float) -> float:
        x0, x1 = self.x0, self.x1
        y = self.c0 * x0 + self.c1 * x1 + self.d * n
        self.x0 = self.a00 * x0 + self.a01 * x1 + self.b0 * n
        if self.order == 2:
            self.x1 = self.a10 * x0 + self.a11 * x1 + self.b1 * n
        return y


class WindModel:
    """``wind_ned(t_us)`` for one run; turbulence advances monotonically in time."""

    def __init__(self, cfg: WindConfig, rng: np.random.Generator, start_us: int = 0) -> None:
        """``start_us``: the first instant asked for (a model built mid-run starts there)."""
        self.cfg = cfg
        sn, se, sd = cfg.steady_ned_m_s
        self._steady: Vec3 = (float(sn), float(se), float(sd))
        self._gusts = [(g.start_s, g.duration_s, g.peak_ned_m_s) for g in cfg.gusts]
        self._constant = not self._gusts and cfg.dryden is None
        self._turb = ZERO3
        self._shapers: list[_Shaper] = []
        self._next_turb_us = start_us
        if cfg.dryden is not None:
            dr = cfg.dryden
            self._turb_period_us = max(1, round(1e6 / dr.update_hz))
            dt = self._turb_period_us * 1e-6
            sv = dr.intensity_m_s if dr.vertical_intensity_m_s is None else dr.vertical_intensity_m_s
            lv = dr.length_scale_m if dr.vertical_length_scale_m is None else dr.vertical_length_scale_m
            tu, tv = dr.length_scale_m / dr.airspeed_m_s, lv / dr.airspeed_m_s
            self._noise = NormalStream(rng)
            self._shapers = [
                _Shaper([1.0], [tu, 1.0], dt, dr.intensity_m_s, rng),
                _Shaper([math.sqrt(3.0) * tu, 1.0], [tu * tu, 2.0 * tu, 1.0], dt, dr.intensity_m_s, rng),
                _Shaper([math.sqrt(3.0) * tv, 1.0], [tv * tv, 2.0 * tv, 1.0], dt, sv, rng),
            ]

    def wind_ned(self, t_us: int) -> Vec3:
        if self._constant:
            return self._steady
        wn, we, wd = self._steady
        if self._shapers:
            while t_us >= self._next_turb_us:
                n1, n2, n3 = self._noise.next3()
                su, sv, sw = self._shapers
                self._turb = (su.step(n1), sv.step(n2), sw.step(n3))
                self._next_turb_us += self._turb_period_us
            tn, te, td = self._turb
            wn, we, wd = wn + tn, we + te, wd + td
        if self._gusts:
            t = t_us * 1e-6
            for start, dur, (pn, pe, pd) in self._gusts:
                if start <= t <= start + dur:
                    k = 0.5 * (1.0 - math.cos(2.0 * math.pi * (t - start) / dur))
                    wn, we, wd = wn + k * pn, we + k * pe, wd + k * pd
        return (wn, we, wd)
