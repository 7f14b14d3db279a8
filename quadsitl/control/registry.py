"""The controllers the stack can fly, by name: one place to add one.

Each entry is a module exposing ``make(model, cfg, dt_s) -> Controller``; ``cfg`` is the
controller profile mapping (validated by the controller's own config dataclass).
"""

from __future__ import annotations

import importlib
from collections.abc import Mapping

from quadsitl.control.base import Controller
from quadsitl.control.model import VehicleModel

CONTROLLER_MODULES: dict[str, str] = {
    "pid": "quadsitl.control.pid",
    "gpi": "quadsitl.control.gpi",
    "tfl": "quadsitl.control.tfl",
}


class UnknownControllerName(ValueError):
    pass


def make_controller(
    name: str, model: VehicleModel, cfg: Mapping[str, object], dt_s: float
) -> Controller:
    module_name = CONTROLLER_MODULES.get(name)
    if module_name is None:
        raise UnknownControllerName(
            f"unknown controller {name!r} (known: {', '.join(CONTROLLER_MODULES)})"
        )
    module = importlib.import_module(module_name)
    return module.make(model, cfg, dt_s)
