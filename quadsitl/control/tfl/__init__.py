"""TFL: path following by dynamic extension and transverse feedback linearisation.

Akhtar, Waslander, Nielsen, "Path following for a quadrotor using dynamic extension and
transverse feedback linearization", IEEE CDC 2012. Modules: ``outputs`` (eqs. 7, 10–16: the
outputs, their Lie derivatives by jets, the decoupling matrix), ``controller`` (eqs. 17–20,
guards, engagement), ``config`` (poles → gains), ``metrics`` (path-following metrics).

``make(model, cfg, dt_s)`` builds the controller from a scenario's ``controller_profile:``
(``preset: gps``: the ``PRESETS`` entry, which the profile's other keys override).
"""

from __future__ import annotations

from collections.abc import Mapping

from qsconfig import from_mapping
from quadsitl.control.model import VehicleModel
from quadsitl.control.presets import with_preset
from quadsitl.control.tfl.config import TflConfig
from quadsitl.control.tfl.controller import TflController

# Named starting points for a profile (``preset: gps`` in ``controller_profile``); the
# defaults of TflConfig are tuned for motion-capture fixes. The daemon flies TFL with the
# ``gps`` preset on GPS-grade fixes (``runtime.wiring.vehicle_controller_profile``), as GPI.
PRESETS: dict[str, dict[str, object]] = {
    # GPS-grade position (Iris `gps`: 10 Hz, 0.5 m / 0.8 m noise, 100 ms latency): the
    # dead-reckoned estimate of a dropout drifts, and its drift and the correction when the
    # fix returns are not pushes the observer may learn (``TflConfig.observer_fix_hold_s``)
    "gps": {"observer_fix_hold_s": 0.5},
}


def make(model: VehicleModel, cfg: Mapping[str, object], dt_s: float) -> TflController:
    return TflController(model, from_mapping(TflConfig, with_preset(cfg or {}, PRESETS), "controller_profile"), dt_s)


__all__ = ["PRESETS", "TflConfig", "TflController", "make"]
