"""GPI trajectory tracking (Fernández-Caballero et al., 2015), yaw-aware, on the shared allocation.

- ``frames.py``      NED/FRD ↔ the paper's z-up frame (the only sign flips)
- ``flatness.py``    N and B of eq. 34 with the thrust's dynamic extension, extended to ψ ≠ 0
- ``config.py``      the profile (``GpiConfig``): every field not in the paper says why
- ``design.py``      pole placement (eq. 53), Hurwitz check, pole-matched δ-form
                     discretisation, roll-off, the injected loop's gains
- ``compensators.py`` the compensator bank (eq. 51, Fig. 2) and its anti-windup
- ``governor.py``    the reference governor (y* + δ, C⁴ returns; not in the paper)
- ``controller.py``  the per-tick step: feedback, eq. 35, limits, dynamic extension, rate loop
- ``kernel.py``      that step's common tick as one kernel on floats and arrays (compiled)
- ``engaged.py``     the controller the stack flies: the kernel where it applies, the wrench
                     as floats (``step_wrench``), its message built when read

``make(model, cfg, dt_s)`` builds it from a scenario's ``controller_profile:`` mapping.
"""

from __future__ import annotations

from collections.abc import Mapping

from qsconfig import from_mapping
from quadsitl.control.gpi.config import AxisPoles, GpiConfig, drag_ned_feedforward
from quadsitl.control.gpi.controller import GpiController
from quadsitl.control.gpi.engaged import EngagedGpi
from quadsitl.control.model import VehicleModel
from quadsitl.control.presets import with_preset

__all__ = ["AxisPoles", "GpiConfig", "GpiController", "PRESETS", "drag_ned_feedforward", "gps_profile", "make"]

# Named starting points for a profile (``preset: gps`` in ``controller_profile``; the other
# keys of the profile override the preset's). The defaults of GpiConfig are the paper's GPI
# tuned for motion-capture fixes.
PRESETS: dict[str, dict[str, object]] = {
    # GPS-grade position (Iris `gps`: 10 Hz, 0.5 m / 0.8 m noise, 100 ms latency). Fed the raw
    # fix, the paper's 7th-order loop cannot be both stable and useful with fixes this noisy
    # and late, so this feeds back the estimator's fused position and velocity (not the
    # paper's structure): ``derivatives: estimated`` (design.Derivatives) — e, ė from the
    # estimate, ë, e⃛ from the model, one integral, 5 poles at 4 rad/s. Round 1 had the
    # compensator rebuild ė from the fused position at 3 rad/s (4 rad/s diverged: the 10 Hz
    # correction steps, differentiated): on the 16 GPS flights of `sampler.py 40 11` it
    # followed at 1.3–6.9× the PID's RMS; injected, see the README's GPI table for the figures.
    # The governor re-anchors only beyond 2 m and brings the offset back at 4 rad/s
    # (acceleration and jerk at 6): at 2 rad/s a 4.9 m take-off step on GPS was 1.46 m RMS
    # (PID 1.27 m), at 4 rad/s 1.20 m.
    "gps": {
        "position_feedback": "filtered",
        "derivatives": "estimated",
        # the inner pair (AxisPoles.inner_rad_s) faster than the outer poles: the loop follows
        # its estimate more tightly without more gain on the fixes. First 20 GPS samples of
        # the envelope: median GPI : PID 1.07 → 1.04, wins 25 → 40 %, 0 crashes; x, y at 7
        # crashed a 3.8 m/s circle on 46 ms rotors; z alone at 7: 1.07 (no gain). The real
        # (integral) pole at 2ω (AxisPoles.real_scale, capped at 0.3/τ): T(s) from the
        # estimate's error to the true error 1.25 → 1.17 at 0.15–0.3 Hz (PID 1.13), with the
        # rate loop below
        "x": {"omega_rad_s": 4.0, "inner_rad_s": 5.5, "real_scale": 2.0},
        "y": {"omega_rad_s": 4.0, "inner_rad_s": 5.5, "real_scale": 2.0},
        "z": {"omega_rad_s": 4.0, "inner_rad_s": 7.0, "real_scale": 2.0},
        # the rate loop at 15 rad/s (the default's 25): the injected loop's attitude mode (k₃,
        # k₂ through the rate loop and the rotors' torque lag, 4–5 Hz; not a designed pole) is
        # damped ζ 0.13 at 25 rad/s on 38 ms rotors, 0.09 with the real pole at 2ω, 0.13 again
        # at 15 (bench/gps_loop_response.py). Rung at 2ω by an estimator reset (envelope row
        # 759: five gated fixes, then the filter took a fix 1 m off in z at 10.5 s), ±2 N·m of
        # torque saturated the allocation, which cut the collective to 14.1 N, and the figure
        # eight sank 4 m onto the ground (0.153 → 3.22 m RMS); at 15 rad/s: 0.149. 10 rad/s
        # (ζ 0.16) flew the envelope as well (median 1.039) but let a 20 %-weak rotor tilt a
        # daemon flight to 35.8°, past the 35° limit (26.8° at 15). Over all 250 GPS samples
        # of the envelope, both changes: median GPI : PID 1.076 → 1.042, wins 28 → 36 %,
        # 0 crashes, 151 rows > 2 % better, 9 worse (at most 1.25×, a step)
        "rate_loop_rad_s": 15.0,
        "reanchor_error_m": 2.0,
        "governor_rad_s": 4.0,
        "governor_fast_rad_s": 6.0,
        # a position step anchors the governor at once (the default's): flown by the loop
        # itself (null), a 1.15 m step on 49 ms rotors saturated the allocation and sank
        # (0.286 m RMS, 0.174 anchored); a take-off into a 2.1 m step on 53 ms rotors: 0.235 →
        # 0.297 anchored. Over the 250 GPS samples of the envelope: median 1.076 (1.08 off)
        "jump_pos_m": 0.05,
        # the former barrier: at 12 rad/s (the motion-capture default) the first 30 GPS samples
        # came out even (6 rows > 2 % better, 4 worse; a circle 1.23× worse), so GPS keeps 8
        "tilt_barrier_rad_s": 8.0,
    },
}


def make(model: VehicleModel, cfg: Mapping[str, object], dt_s: float) -> EngagedGpi:
    """The controller for ``model`` at period ``dt_s``; profile errors are SchemaError."""
    config = from_mapping(GpiConfig, with_preset(cfg, PRESETS), "controller_profile")
    slow = None
    if config.fix_schedule and "preset" not in cfg:
        slow_cfg = from_mapping(GpiConfig, with_preset(gps_profile(model), PRESETS), "controller_profile (gps preset)")
        slow = EngagedGpi(model, slow_cfg, dt_s)
    return EngagedGpi(model, config, dt_s, slow_fix=slow)


def gps_profile(model: VehicleModel) -> dict[str, object]:
    """The profile GPI flies on GPS-grade fixes: the ``gps`` preset (with, by default, the
    model's drag fed forward: the daemon's choice on GPS), the fix schedule's slow side."""
    return {"preset": "gps", "fix_schedule": False}
