"""The degree-9 smoothstep: rest at both ends, its two evaluations agree, the peaks users size
moves with are the true maxima, and the ramped phase integrates the ramped rate."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.optimize import brentq

from mission.primitives import (
    SMOOTHSTEP9_DERIVS,
    SMOOTHSTEP9_INTEGRAL,
    SMOOTHSTEP9_INTEGRAL_POLY,
    SMOOTHSTEP9_PEAK_ACC,
    SMOOTHSTEP9_PEAK_RATE,
    poly_eval,
    ramp_phase,
    smoothstep9,
    wrap_pi,
)


@pytest.mark.parametrize("tau", [0.0, 1.0])
def test_at_rest_at_both_ends(tau: float) -> None:
    s = [poly_eval(c, tau) for c in SMOOTHSTEP9_DERIVS]
    assert s[0] == pytest.approx(tau, abs=1e-12)
    assert s[1:] == pytest.approx([0.0] * 4, abs=1e-9)


@pytest.mark.parametrize("tau", np.linspace(0.01, 0.99, 17))
def test_closed_form_matches_the_coefficient_tables(tau: float) -> None:
    closed = smoothstep9(float(tau))
    table = [poly_eval(c, float(tau)) for c in SMOOTHSTEP9_DERIVS]
    assert closed == pytest.approx(table, rel=1e-12, abs=1e-9)


def test_clamped_outside_the_unit_interval() -> None:
    assert smoothstep9(-0.5) == (0.0,) * 5
    assert smoothstep9(1.5) == (1.0, 0.0, 0.0, 0.0, 0.0)


def test_peaks_are_the_true_maxima() -> None:
    s1, s2, s3 = (lambda x, c=c: poly_eval(c, x) for c in SMOOTHSTEP9_DERIVS[1:4])
    assert SMOOTHSTEP9_PEAK_RATE == pytest.approx(s1(0.5), rel=1e-15)
    # |s″| peaks where s‴ = 0 inside (0, ½) (and, by symmetry, at its mirror image)
    tau_star = brentq(s3, 0.05, 0.45)
    assert SMOOTHSTEP9_PEAK_ACC == pytest.approx(abs(s2(tau_star)), rel=1e-6)
    assert poly_eval(SMOOTHSTEP9_INTEGRAL_POLY, 1.0) == pytest.approx(SMOOTHSTEP9_INTEGRAL, rel=1e-12)


@pytest.mark.parametrize("t_s", [0.3, 1.0, 1.7, 2.5])
def test_ramp_phase_derivatives_by_finite_differences(t_s: float) -> None:
    rate, ramp_s, h = 0.8, 2.0, 1e-5
    phi = ramp_phase(t_s, rate, ramp_s)
    for k in range(3):
        fd = (ramp_phase(t_s + h, rate, ramp_s)[k] - ramp_phase(t_s - h, rate, ramp_s)[k]) / (2 * h)
        assert phi[k + 1] == pytest.approx(fd, rel=1e-6, abs=1e-8)
    # the ramp's integral, continued at the held rate
    tau = min(t_s / ramp_s, 1.0)
    expected = rate * ramp_s * poly_eval(SMOOTHSTEP9_INTEGRAL_POLY, tau) + rate * max(t_s - ramp_s, 0.0)
    assert phi[0] == pytest.approx(expected, rel=1e-12)


def test_wrap_pi_range() -> None:
    assert wrap_pi(3 * math.pi) == pytest.approx(-math.pi)
    assert wrap_pi(-0.25) == -0.25
