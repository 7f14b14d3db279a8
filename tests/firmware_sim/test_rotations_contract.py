"""The shared rotation helpers against scipy (the oracle), and their conventions."""

from __future__ import annotations

import math

import numpy as np
import pytest
from scipy.spatial.transform import Rotation

from firmware_sim import rotations as rot


@pytest.fixture
def rng() -> np.random.Generator:
    return np.random.default_rng(1234)


def _random_quat(rng: np.random.Generator) -> rot.Quat:
    return rot.from_scipy(Rotation.random(random_state=rng))


def test_rotate_matches_scipy_and_dcm(rng) -> None:
    for _ in range(50):
        q = _random_quat(rng)
        v = tuple(rng.normal(size=3))
        expected = rot.to_scipy(q).apply(v)
        assert np.allclose(rot.quat_rotate(q, v), expected, atol=1e-12)
        assert np.allclose(np.array(rot.quat_to_dcm(q)) @ np.array(v), expected, atol=1e-12)
        back = rot.quat_rotate_inv(q, rot.quat_rotate(q, v))
        assert np.allclose(back, v, atol=1e-12)


def test_product_composes_rotations(rng) -> None:
    a, b = _random_quat(rng), _random_quat(rng)
    v = (0.3, -1.2, 2.0)
    assert np.allclose(
        rot.quat_rotate(rot.quat_mul(a, b), v), rot.quat_rotate(a, rot.quat_rotate(b, v)), atol=1e-12
    )


def test_euler_round_trip_is_zyx(rng) -> None:
    for _ in range(50):
        roll, pitch, yaw = rng.uniform(-3.1, 3.1), rng.uniform(-1.5, 1.5), rng.uniform(-3.1, 3.1)
        q = rot.quat_from_euler(roll, pitch, yaw)
        expected = Rotation.from_euler("ZYX", [yaw, pitch, roll]).as_matrix()
        assert np.allclose(rot.quat_to_dcm(q), expected, atol=1e-12)
        assert np.allclose(rot.quat_to_euler(q), (roll, pitch, yaw), atol=1e-9)


def test_yaw_turns_body_forward_toward_east() -> None:
    q = rot.quat_from_euler(0.0, 0.0, math.pi / 2)
    assert np.allclose(rot.quat_rotate(q, (1.0, 0.0, 0.0)), (0.0, 1.0, 0.0), atol=1e-12)


def test_rotvec_and_tilt(rng) -> None:
    for _ in range(20):
        rv = tuple(rng.normal(size=3))
        assert np.allclose(
            rot.quat_to_dcm(rot.quat_from_rotvec(rv)), Rotation.from_rotvec(rv).as_matrix(), atol=1e-12
        )
    assert rot.tilt_rad(rot.quat_from_euler(0.3, 0.0, 1.0)) == pytest.approx(0.3)
    assert rot.wrap_pi(3 * math.pi) == pytest.approx(-math.pi)
