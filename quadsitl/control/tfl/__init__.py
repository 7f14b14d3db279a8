"""TFL: path following by dynamic extension and transverse feedback linearisation.

Akhtar, Waslander, Nielsen, "Path following for a quadrotor using dynamic extension and
transverse feedback linearization", IEEE CDC 2012. Modules: ``outputs`` (eqs. 7, 10–16: the
outputs, their Lie derivatives by jets, the decoupling matrix), ``controller`` (eqs. 17–20,
guards, engagement), ``config`` (poles → gains), ``metrics`` (path-following metrics).

``make(model, cfg, dt_s)`` builds the controller from a scenario's ``controller_profile:``.
"""

from __future__ import annotations

from collections.abc import Mapping

from qsconfig import from_mapping
from quadsitl.control.model import VehicleModel
from quadsitl.control.tfl.config import TflConfig
from quadsitl.control.tfl.controller import TflController


def make(model: VehicleModel, cfg: Mapping[str, object], dt_s: float) -> TflController:
    return TflController(model, from_mapping(TflConfig, cfg or {}, "controller_profile"), dt_s)


__all__ = ["TflConfig", "TflController", "make"]
