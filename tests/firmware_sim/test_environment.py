"""Wind: steady, 1 − cos gusts, Dryden turbulence intensity and correlation; seeded."""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim.environment import DrydenConfig, GustConfig, WindConfig, WindModel
from qsconfig import SchemaError, from_mapping


def rng(seed: int = 0) -> np.random.Generator:
    return np.random.default_rng(seed)


def test_steady_wind_is_constant() -> None:
    w = WindModel(WindConfig(steady_ned_m_s=(3.0, -1.0, 0.5)), rng())
    assert w.wind_ned(0) == w.wind_ned(123_456_789) == (3.0, -1.0, 0.5)


def test_gust_has_one_minus_cosine_shape() -> None:
    g = GustConfig(start_s=2.0, duration_s=1.0, peak_ned_m_s=(0.0, 4.0, -2.0))
    w = WindModel(WindConfig(steady_ned_m_s=(1.0, 0.0, 0.0), gusts=(g,)), rng())
    assert w.wind_ned(1_999_000) == (1.0, 0.0, 0.0)
    assert w.wind_ned(2_500_000) == pytest.approx((1.0, 4.0, -2.0))  # peak at mid-duration
    assert w.wind_ned(2_250_000) == pytest.approx((1.0, 2.0, -1.0))  # ½(1 − cos(π/2)) = ½
    assert w.wind_ned(3_000_001) == (1.0, 0.0, 0.0)


def test_dryden_turbulence_has_configured_intensity_and_correlation() -> None:
    cfg = DrydenConfig(intensity_m_s=1.5, length_scale_m=10.0, vertical_intensity_m_s=0.5,
                       airspeed_m_s=10.0, update_hz=100.0)
    w = WindModel(WindConfig(dryden=cfg), rng(7))
    series = np.array([w.wind_ned(k * 10_000) for k in range(200_000)])  # 2000 s at 100 Hz
    np.testing.assert_allclose(series.std(axis=0), (1.5, 1.5, 0.5), rtol=0.1)
    np.testing.assert_allclose(series.mean(axis=0), 0.0, atol=0.15)
    # longitudinal form is first-order: autocorrelation e^(−V τ / L) at lag τ = L / V = 1 s
    n = series[:, 0] - series[:, 0].mean()
    rho = float(np.dot(n[:-100], n[100:]) / np.dot(n, n))
    assert rho == pytest.approx(math.exp(-1.0), abs=0.08)


def test_turbulence_is_seeded() -> None:
    cfg = WindConfig(dryden=DrydenConfig(intensity_m_s=1.0))
    a = [WindModel(cfg, rng(1)).wind_ned(k * 10_000) for k in range(1)]
    w1, w2, w3 = WindModel(cfg, rng(1)), WindModel(cfg, rng(1)), WindModel(cfg, rng(2))
    s1 = [w1.wind_ned(k * 10_000) for k in range(500)]
    s2 = [w2.wind_ned(k * 10_000) for k in range(500)]
    s3 = [w3.wind_ned(k * 10_000) for k in range(500)]
    assert s1 == s2 and s1 != s3 and a[0] == s1[0]


def test_wind_config_loads_from_a_scenario_mapping() -> None:
    cfg = from_mapping(WindConfig, {"steady_ned_m_s": [1, 0, 0],
                                    "gusts": [{"start_s": 1, "duration_s": 2, "peak_ned_m_s": [0, 3, 0]}],
                                    "dryden": {"intensity_m_s": 0.8}}, "wind")
    assert cfg.gusts[0].peak_ned_m_s == (0.0, 3.0, 0.0) and cfg.dryden.length_scale_m == 100.0
    with pytest.raises(SchemaError) as info:
        from_mapping(WindConfig, {"gusts": [{"start_s": 1, "duration_s": 0, "peak_ned_m_s": [0, 3, 0]}]},
                     "wind")
    assert info.value.key_path == "wind.gusts[0]" and "duration_s" in info.value.reason
