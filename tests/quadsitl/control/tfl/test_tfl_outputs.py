"""TFL outputs: Lie derivatives against finite differences of the extended vector field,
the decoupling matrix D (eq. 12) against finite differences along the input fields, and
det D against the closed form of eq. 13 for the paper's curve.

The reference here is the readable numpy vector field of the dynamic extension (eq. 7) in
NED/FRD: x = (p, v, q, ω, T, Ṫ), ṗ = v, v̇ = g e₃ − (T/m) R e₃ − R K Rᵀ v, q̇ = ½ q ⊗ (0, ω),
ω̇ = J⁻¹(τ − ω × Jω), Ṫ = Ṫ, T̈ = u₁; K the body linear drag per kilogram (0: the paper's
model; anisotropic: the TFL's drag addition, exact including its entry into D).
"""

from __future__ import annotations

import math

import numpy as np
import pytest

from firmware_sim.rotations import quat_from_euler, quat_mul, quat_normalize, quat_to_dcm
from mission.paths import Circle, Helix, PolyGraph, WaypointSpline, YawCommand, YawMode, project
from quadsitl.control.tfl.outputs import evaluate

M, G = 1.1, 9.8
J = np.array([[1.0, 0.02, -0.01], [0.02, 1.2, 0.03], [-0.01, 0.03, 0.9]])
JINV = np.linalg.inv(J)
JT = tuple(map(tuple, J))
JINVT = tuple(map(tuple, JINV))

PAPER = PolyGraph(coeffs=(0.0, -0.6, 0.11, -0.006, 1e-4), z_m=-3.0, x_range_m=(-20.0, 50.0))
PATHS = {
    "paper": PAPER,
    "circle": Circle(center_ned_m=(1.0, 2.0, -3.0), radius_m=4.0),
    "helix": Helix(center_ned_m=(0.0, 0.0, -3.0), radius_m=3.0, climb_per_turn_m=2.0, clockwise=False),
    "spline": WaypointSpline(waypoints_ned_m=((0, 0, -2), (6, 1, -2.5), (8, 7, -3), (1, 8, -2)), closed=True),
}
DRAGS = {"none": None, "body": (0.37, 0.42, 0.07)}  # 1/s; iris-like: 0.555/1.5 horizontal
YAWS = {
    "sine": YawCommand(mode=YawMode.SINE, amplitude_rad=0.7, wavenumber_rad_m=0.9, phase_rad=0.3),
    "tangent": YawCommand(mode=YawMode.TANGENT, yaw_rad=0.2),
}


def _field(x: np.ndarray, u: np.ndarray, drag=None) -> np.ndarray:
    v, q, w, T, Td = x[3:6], x[6:10], x[10:13], x[13], x[14]
    R = np.array(quat_to_dcm(tuple(q)))
    dv = np.array([0.0, 0.0, G]) - (T / M) * R[:, 2]
    if drag is not None:
        dv = dv - R @ (np.array(drag) * (R.T @ v))
    dq = 0.5 * np.array(quat_mul(tuple(q), (0.0, *w)))
    dw = JINV @ (u[1:] - np.cross(w, J @ w))
    return np.concatenate([v, dv, dq, dw, [Td, u[0]]])


def _outputs(path, yaw, x: np.ndarray, guess: float, drag=None, inertia=(JT, JINVT)):
    q = quat_normalize(tuple(x[6:10]))
    p = tuple(x[0:3])
    pr = project(path, p, guess)
    s0 = path.arc_length(pr.lam)
    return evaluate(path, pr.lam, pr.g_lam, s0, p, tuple(x[3:6]), quat_to_dcm(q), tuple(x[10:13]),
                    float(x[13]), float(x[14]), M, G, *inertia, yaw, drag), pr.lam


def _chains(out):
    xi1, xi2, eta1, eta2, lf4, D, _ = out
    # each chain: (values up to the last "free" derivative, the drift term, D row)
    return [(xi1, lf4[0], D[0]), (xi2, lf4[1], D[1]), (eta1, lf4[2], D[2]), (eta2, lf4[3], D[3])]


def _random_state(path, rng) -> np.ndarray:
    lo, hi = path.param_range
    if path.closed:
        lo, hi = 0.0, path.period
    lo, hi = max(lo, -3.0), min(hi, 15.0)
    lam = rng.uniform(lo, hi)
    sig = np.array(path.derivs(lam, 0)[0])
    p = sig + rng.normal(scale=0.3, size=3)
    q = quat_from_euler(rng.uniform(-0.4, 0.4), rng.uniform(-0.4, 0.4), rng.uniform(-3, 3))
    return np.concatenate([p, rng.normal(scale=1.0, size=3), q, rng.normal(scale=0.5, size=3),
                           [M * G * rng.uniform(0.7, 1.3), rng.normal(scale=2.0)]])


@pytest.mark.parametrize("drag_name", list(DRAGS))
@pytest.mark.parametrize("yaw_name", list(YAWS))
@pytest.mark.parametrize("path_name", list(PATHS))
def test_lie_derivatives_match_finite_differences(path_name: str, yaw_name: str, drag_name: str) -> None:
    path, yaw, drag = PATHS[path_name], YAWS[yaw_name], DRAGS[drag_name]
    rng = np.random.default_rng(sum(map(ord, path_name + yaw_name)))
    eps = 1e-6
    for _ in range(4):
        x = _random_state(path, rng)
        out, lam = _outputs(path, yaw, x, None, drag)
        f0 = _field(x, np.zeros(4), drag)
        plus, _ = _outputs(path, yaw, x + eps * f0, lam, drag)
        minus, _ = _outputs(path, yaw, x - eps * f0, lam, drag)
        for (vals, lf, _), (vp, _, _), (vm, _, _) in zip(_chains(out), _chains(plus), _chains(minus)):
            if vals is out[3]:  # π₂ is wrapped to [−π, π): unwrap the difference
                dv0 = math.remainder(vp[0] - vm[0], 2 * math.pi)
                fd = [dv0 / (2 * eps), (vp[1] - vm[1]) / (2 * eps)]
            else:
                fd = [(vp[k] - vm[k]) / (2 * eps) for k in range(len(vals))]
            claimed = list(vals[1:]) + [lf]  # L_f of entry k is entry k+1; of the last, the drift
            for a, b in zip(fd, claimed):
                assert a == pytest.approx(b, rel=1e-5, abs=1e-5)
        # Decoupling matrix: L_g of the last chain entry is the D row; of earlier entries, zero.
        dirs = [np.zeros(15) for _ in range(4)]
        dirs[0][14] = 1.0  # u₁ drives Ṫ
        for j in range(3):
            dirs[j + 1][10:13] = JINV[:, j]  # τ_j drives ω̇ = J⁻¹ τ
        for i, d in enumerate(dirs):
            plus, _ = _outputs(path, yaw, x + eps * d, lam, drag)
            minus, _ = _outputs(path, yaw, x - eps * d, lam, drag)
            for (vals, _, row), (vp, _, _), (vm, _, _) in zip(_chains(out), _chains(plus), _chains(minus)):
                fd = [(vp[k] - vm[k]) / (2 * eps) for k in range(len(vals))]
                for k in range(len(vals) - 1):
                    assert abs(fd[k]) < 1e-6
                assert fd[-1] == pytest.approx(row[i], rel=1e-5, abs=1e-6)


def _state_on_path(path, lam: float, roll: float, pitch: float, yaw: float, T: float) -> np.ndarray:
    d = path.derivs(lam, 1)
    return np.concatenate([d[0], [0.3, -0.2, 0.1], quat_from_euler(roll, pitch, yaw), [0.1, -0.2, 0.05], [T, 0.4]])


@pytest.mark.parametrize("lam", [-2.0, 0.0, 3.3, 7.5, 12.0, 25.0])
def test_decoupling_determinant_has_the_form_of_eq13_on_the_paper_curve(lam: float) -> None:
    # Given the paper's curve, diagonal inertia, a state on the path
    Jd = (1.0, 1.1, 0.9)
    jt = ((Jd[0], 0.0, 0.0), (0.0, Jd[1], 0.0), (0.0, 0.0, Jd[2]))
    jinvt = ((1 / Jd[0], 0.0, 0.0), (0.0, 1 / Jd[1], 0.0), (0.0, 0.0, 1 / Jd[2]))
    roll, pitch, T = 0.3, -0.2, 10.5
    x = _state_on_path(PAPER, lam, roll, pitch, 0.7, T)
    out, _ = _outputs(PAPER, YAWS["sine"], x, None, inertia=(jt, jinvt))
    D = np.array(out[5])
    grads = np.array(out[6][4])
    # When: eq. 13 in our frames (torque inputs, so no L²): det D = −(c_φ/c_θ) T² det[∇α; ∇π₁]/(m³ IxIyIz)
    det = np.linalg.det(D)
    expected = -(math.cos(roll) / math.cos(pitch)) * T**2 * np.linalg.det(grads) / (M**3 * np.prod(Jd))
    assert det == pytest.approx(expected, rel=1e-9)
    # and with the paper's own implicit functions α₁ = y − poly(x), α₂ = z − z₀, the same form
    # holds with its factor (σ₂′∂ₓα₁ − σ₁′∂ᵧα₁)∂_zα₂ in place of det[∇α; ∇π₁]·G_λ:
    d1 = PAPER.derivs(lam, 1)[1]
    g_lam = d1[0] ** 2 + d1[1] ** 2  # on the path
    dx_a1, dy_a1, dz_a2 = -d1[1], 1.0, 1.0
    paper_factor = (d1[1] * dx_a1 - d1[0] * dy_a1) * dz_a2
    # ∇s₁ = (∇α₁)/|σ′| and ∇s₂ = ∇α₂ on this curve, and ∇S = σ′/|σ′|: det[∇s; ∇S] = −factor/G_λ
    assert np.linalg.det(grads) == pytest.approx(-paper_factor / g_lam, rel=1e-9)
    assert abs(det) > 1e-3


@pytest.mark.parametrize("path_name", list(PATHS))
def test_decoupling_matrix_is_nonsingular_on_the_path(path_name: str) -> None:
    path = PATHS[path_name]
    rng = np.random.default_rng(7)
    for _ in range(20):
        lo, hi = (0.0, path.period) if path.closed else (max(path.param_range[0], -3), min(path.param_range[1], 15))
        x = _state_on_path(path, rng.uniform(lo, hi), rng.uniform(-0.6, 0.6), rng.uniform(-0.6, 0.6),
                           rng.uniform(-3, 3), M * G)
        D = np.array(_outputs(path, YAWS["tangent"], x, None)[0][5])
        assert np.linalg.cond(D) < 1e4
