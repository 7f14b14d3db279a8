"""The GPI reference governor's adaptive return rate and position-jump anchoring
(``GpiConfig.governor_max_rad_s``, ``governor_snap_frac``, ``jump_pos_m``)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

from mission.trajectory_specs import trajectory_from_spec
from qsconfig import SchemaError
from quadsitl.control.gpi import make
from quadsitl.control.gpi.governor import AdaptiveRate, ReferenceGovernor, governor_transition, tilt_acc_authority_rad_s2, unit_peaks

sys.path.insert(0, str(Path(__file__).parents[1]))
from plant import IRIS, model_of

DT = 0.002
BUDGET = AdaptiveRate(max_rad_s=10.0, acc_m_s2=5.0, jerk_m_s3=50.0)


def _peaks(rate_rad_s: float, pos: float, vel: float) -> tuple[float, float]:
    """Peak |δ̈|, |δ⃛| of the slow chain's response from (pos, vel, 0, 0), by its own Φ."""
    phi = np.array(governor_transition(rate_rad_s, DT))
    x, pa, pj = np.array([pos, vel, 0.0, 0.0]), 0.0, 0.0
    for _ in range(round(4.0 / DT)):
        pa, pj = max(pa, abs(x[2])), max(pj, abs(x[3]))
        x = phi @ x
    return pa, pj


@pytest.mark.parametrize(("pos", "vel"), [(0.0, 0.3), (0.0, 0.9), (0.0, 3.0), (0.4, 0.0), (2.0, 0.0), (0.3, 0.6)])
def test_the_chosen_rate_keeps_the_return_within_the_budgets(pos, vel):
    gov = ReferenceGovernor(5.0, 6.0, DT, 0.05, 0.5, 0.05, BUDGET)
    k = gov.choose_rate((pos, 0.0, 0.0), (0.0, vel, 0.0), 0.0)
    w = gov.rates[k]
    acc, jerk = _peaks(w, pos, vel)
    if k > 0:  # faster than the base rate only within the budgets
        assert acc <= BUDGET.acc_m_s2 + 1e-9 and jerk <= BUDGET.jerk_m_s3 + 1e-9, (w, acc, jerk)
    if w < BUDGET.max_rad_s:  # and the next step up the grid would break one of the bounds
        up = w + BUDGET.grid_rad_s
        ap, av, jp, jv = gov.peaks
        assert pos * up * up * ap + vel * up * av > BUDGET.acc_m_s2 or pos * up**3 * jp + vel * up * up * jv > BUDGET.jerk_m_s3


def test_small_offsets_return_faster_and_the_reference_acceleration_uses_the_budget():
    gov = ReferenceGovernor(5.0, 6.0, DT, 0.05, 0.5, 0.05, BUDGET)
    small = gov.rates[gov.choose_rate((0.0, 0.0, 0.0), (0.5, 0.0, 0.0), 0.0)]
    large = gov.rates[gov.choose_rate((0.0, 0.0, 0.0), (3.0, 0.0, 0.0), 0.0)]
    busy = gov.rates[gov.choose_rate((0.0, 0.0, 0.0), (0.5, 0.0, 0.0), 4.5)]
    assert small > 8.0 and large == 5.0 and busy < small, (small, large, busy)
    # the fixed governor (governor_max_rad_s: null) has one rate
    assert ReferenceGovernor(5.0, 6.0, DT, 0.05, 0.5).rates == (5.0,)


def _peak_snap(rate_rad_s: float, pos: float, vel: float) -> float:
    """Peak |δ⁽⁴⁾| of the slow chain's response from (pos, vel, 0, 0), sampled."""
    w, phi = rate_rad_s, np.array(governor_transition(rate_rad_s, DT))
    a = np.array([w**4, 4.0 * w**3, 6.0 * w**2, 4.0 * w])
    x, peak = np.array([pos, vel, 0.0, 0.0]), 0.0
    for _ in range(round(4.0 / DT)):
        peak = max(peak, abs(float(a @ x)))
        x = phi @ x
    return peak


@pytest.mark.parametrize(("pos", "vel"), [(0.0, 0.9), (0.0, 0.2), (0.0, 1.5), (0.5, 0.0), (0.3, 0.6)])
def test_the_snap_budget_holds_the_rate_where_the_velocity_offset_asks_for_more_than_the_rotors_give(pos, vel):
    snap = AdaptiveRate(max_rad_s=10.0, acc_m_s2=5.0, jerk_m_s3=50.0, snap_m_s4=300.0)
    free = ReferenceGovernor(5.0, 6.0, DT, 0.05, 0.5, 0.05, BUDGET)
    held = ReferenceGovernor(5.0, 6.0, DT, 0.05, 0.5, 0.05, snap)
    w_free = free.rates[free.choose_rate((pos, 0.0, 0.0), (0.0, vel, 0.0), 0.0)]
    k = held.choose_rate((pos, 0.0, 0.0), (0.0, vel, 0.0), 0.0)
    w = held.rates[k]
    assert w <= w_free
    if k > 0:  # above the base rate only within the budget: the velocity part's sampled peak snap
        assert _peak_snap(w, 0.0, vel) <= 300.0 + 1e-6
    if w < w_free:  # held by the snap: one step up the grid would break it
        assert _peak_snap(w + snap.grid_rad_s, 0.0, vel) > 300.0
    if vel == 0.0:  # a position offset alone: the snap is not what holds it
        assert w == w_free
    # the peak is at the anchor: |δ₀|ω⁴ + 4|δ̇₀|ω³ of the same signs
    assert _peak_snap(w, pos, vel) == pytest.approx(pos * w**4 + 4.0 * vel * w**3, rel=1e-9)
    # a 0.9 m/s velocity-step entry (envelope row 257): above 8 rad/s free, the base rate held
    if (pos, vel) == (0.0, 0.9):
        assert w_free > 8.0 and w == 5.0, (w_free, w)


def test_the_tilt_acceleration_authority_of_the_iris():
    # pitch: four rotors 0.13 m from the y axis, (7.066 − 3.677) N of margin each, Iyy 0.029125
    assert tilt_acc_authority_rad_s2(model_of(IRIS)) == pytest.approx(4 * 0.13 * (7.0664 - 1.5 * 9.80665 / 4) / 0.029125, rel=0.02)


def test_the_snap_budget_is_the_reconstructed_loops_only():
    # the defaults (eq. 51's reconstructed derivatives): 0.5 × g × the iris's 60.5 rad/s²
    assert make(model_of(IRIS), {}, DT).governor.adaptive.snap_m_s4 == pytest.approx(0.5 * 9.80665 * 60.5, rel=0.01)
    # the gps preset's injected loop measures ė; and the setting switches it off
    assert make(model_of(IRIS), {"preset": "gps"}, DT).governor.adaptive.snap_m_s4 is None
    assert make(model_of(IRIS), {"governor_snap_frac": None}, DT).governor.adaptive.snap_m_s4 is None


def test_unit_peaks_match_the_sampled_response():
    ap, av, jp, jv = unit_peaks()
    acc_p, jerk_p = _peaks(1.0, 1.0, 0.0)
    acc_v, jerk_v = _peaks(1.0, 0.0, 1.0)
    assert (acc_p, acc_v, jerk_p, jerk_v) == pytest.approx((ap, av, jp, jv), rel=2e-3)


def test_a_position_step_is_a_jump_and_a_smooth_move_is_not():
    gov = ReferenceGovernor(5.0, 6.0, DT, 0.05, 0.5, 0.05)
    step = trajectory_from_spec({"kind": "step", "start_ned_m": [0.0, 0.0, -2.0], "target_ned_m": [1.0, 0.0, -2.0], "t_step_s": 1.0})
    moves = trajectory_from_spec({"kind": "waypoints", "points_ned_m": [[0, 0, -2], [3, 0, -2]], "segment_s": [2.0]})
    jumps = [t for t in np.arange(0.0, 2.0, DT) if gov.jumped(round(t * 1e6), step.sample(float(t)))]
    assert len(jumps) == 1 and abs(jumps[0] - 1.0) <= DT, jumps
    gov.reset()
    assert not any(gov.jumped(round(t * 1e6), moves.sample(float(t))) for t in np.arange(0.0, 2.5, DT))
    off = ReferenceGovernor(5.0, 6.0, DT, 0.05, 0.5, None)
    assert not any(off.jumped(round(t * 1e6), step.sample(float(t))) for t in np.arange(0.0, 2.0, DT))


@pytest.mark.parametrize("bad", [{"governor_max_rad_s": 4.0}, {"governor_acc_frac": 0.0}, {"governor_jerk_m_s3": -1.0},
                                 {"governor_snap_frac": 0.0}, {"jump_pos_m": 0.0}])
def test_bad_governor_settings_are_refused(bad):
    with pytest.raises(SchemaError):
        make(model_of(IRIS), bad, DT)
