"""Headless TFL flights of the shipped path scenarios (in-process, lockstep, seeded).

- tfl-paper: the paper's section VI — after convergence the transverse error stays under
  1 cm (noise-free sensors, model 10 % / 1 % off), and the vehicle stops (20–40 s) and
  reverses (after 40 s) on the path, with η₁₂ and η₂₁ tracking their references (Fig. 3).
- tfl-circle: a closed path, several laps at constant speed, yaw along the tangent.
- tfl-spline: a waypoint spline with wind and sensor noise: transverse RMS under 1.25 cm.
"""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np

from quadsitl.runtime.flight import build_flight, fly
from quadsitl.scenario import load_scenario

EXAMPLES = Path(__file__).resolve().parents[2] / "mission" / "examples"


def _fly(name: str):
    flight = build_flight(load_scenario(EXAMPLES / name))
    rows = []

    def record(es) -> None:
        out = es.last_output
        if out is not None and out.signals:
            sig = dict(out.signals)
            rows.append((es.t_us * 1e-6, sig["eta11_lambda_m"], sig["eta12_speed_m_s"], sig["eta12_ref_m_s"],
                         sig["eta21_yaw_rad"], sig["eta21_ref_rad"], out.status.value))
    flight.es.add_observer(50_000, record)
    metrics = fly(flight)
    t, lam, speed, speed_ref, yaw, yaw_ref = (np.array([r[i] for r in rows]) for i in range(6))
    return metrics, t, lam, speed, speed_ref, yaw, yaw_ref, [r[6] for r in rows]


def test_tfl_paper_converges_to_the_path_stops_and_reverses() -> None:
    metrics, t, lam, speed, _, yaw, yaw_ref, status = _fly("tfl-paper.yaml")
    assert metrics["crashed"] is False
    assert metrics["max_transverse_err_m"] < 2.8e-4  # after convergence (metrics_after_s = 15); measured 9.4e-5 m
    assert metrics["rms_yaw_err_rad"] < 0.02  # measured 0.0063
    # moves forward, stops, reverses (η₁₁ = arc length)
    i20, i40 = np.searchsorted(t, 20.0), np.searchsorted(t, 40.0)
    assert lam[i20] - lam[0] > 15.0
    still = (t > 30.0) & (t < 40.0)
    assert np.max(np.abs(speed[still])) < 0.02 and np.ptp(lam[still]) < 0.05
    back = t > 50.0
    assert np.all(np.abs(speed[back] + 1.0) < 0.05)
    assert lam[-1] < lam[i40] - 15.0
    # η₂₁ tracks sin(η₁₁) once converged (the paper's Fig. 3 lower panel)
    late = t > 15.0
    assert np.allclose(yaw_ref[late], np.sin(lam[late]), atol=1e-9)
    assert np.max(np.abs(np.vectorize(math.remainder)(yaw[late] - yaw_ref[late], 2 * math.pi))) < 0.05
    assert all(s == "ok" for s, ti in zip(status, t) if ti > 5.0)


def test_tfl_circle_flies_laps_at_constant_speed_facing_the_tangent() -> None:
    metrics, t, lam, _, *_ = _fly("tfl-circle.yaml")
    assert metrics["crashed"] is False
    assert metrics["rms_transverse_err_m"] < 0.002  # measured 0.70 mm
    assert metrics["rms_speed_err_m_s"] < 0.006  # measured 0.0021 m/s
    assert metrics["rms_yaw_err_rad"] < 0.002  # measured 0.00059 rad
    laps = (lam[-1] - lam[0]) / (2 * math.pi * 5.0)
    assert laps > 2.0  # λ unwrapped across laps (several times the 31.4 m length)
    assert np.all(np.diff(lam[t > 12.0]) > 0.0)


def test_tfl_spline_with_wind_and_noise_keeps_transverse_rms_under_2cm() -> None:
    metrics, t, lam, speed, *_ = _fly("tfl-spline.yaml")
    assert metrics["crashed"] is False
    assert metrics["rms_transverse_err_m"] < 0.0125  # measured 4.2 mm
    assert metrics["max_transverse_err_m"] < 0.033  # measured 11.2 mm
    assert lam[np.searchsorted(t, 29.0)] > 35.0  # it did fly most of the 46 m path
    # and stopped on it: v_ref = 0 from 30 s; speed mode holds no position, so turbulence
    # moves it a little along the path, but it stays put to within a metre or two
    i33 = np.searchsorted(t, 38.0)  # the prefiltered stop takes ~5 s
    assert np.max(np.abs(lam[i33:] - lam[i33])) < 2.0 and np.mean(np.abs(speed[i33:])) < 0.25
