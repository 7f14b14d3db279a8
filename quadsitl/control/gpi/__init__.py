"""GPI trajectory tracking (Fernández-Caballero et al., 2015), yaw-aware, on the shared allocation.

- ``frames.py``      NED/FRD ↔ the paper's z-up frame (the only sign flips)
- ``flatness.py``    N and B of eq. 34 with the thrust's dynamic extension, extended to ψ ≠ 0
- ``design.py``      profile, pole placement (eq. 53), Hurwitz check, pole-matched δ-form
                     discretisation, roll-off
- ``controller.py``  the per-tick step: compensators (eq. 51), eq. 35, limits, rate loop

``make(model, cfg, dt_s)`` builds it from a scenario's ``controller_profile:`` mapping.
"""

from __future__ import annotations

from collections.abc import Mapping

from firmware_sim.schema import from_mapping
from quadsitl.control.gpi.controller import GpiController
from quadsitl.control.gpi.design import AxisPoles, GpiConfig
from quadsitl.control.model import VehicleModel

__all__ = ["AxisPoles", "GpiConfig", "GpiController", "make"]


def make(model: VehicleModel, cfg: Mapping[str, object], dt_s: float) -> GpiController:
    """The controller for ``model`` at period ``dt_s``; profile errors are SchemaError."""
    config = from_mapping(GpiConfig, cfg, "controller_profile")
    return GpiController(model, config, dt_s)
