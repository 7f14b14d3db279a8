"""The controllers the stack can fly, by name, and what each one flies: one place to add one.

Each entry is a module exposing ``make(model, cfg, dt_s) -> Controller``; ``cfg`` is the
controller profile mapping (validated by the controller's own config dataclass).

Two kinds of reference exist (``control.base.Setpoint.ref``): a *trajectory* (a
``FlatReference`` sampled from time-parameterised flat outputs) and a *path* (a
``mission.paths.PathReference``: a curve with a motion and a yaw command along it). GPI
tracks trajectories (its paper's problem), TFL follows paths (its paper's), the PID baseline
flies both (paths by tracking their projection, ``control.pid_path``).

A controller *choice* (``mission.mavlink_items.CONTROLLERS``, numbered as on the wire: the
QS_CTRL / QS_CTRL_GND parameters, the USER_4 mission item) names which controller flies each
kind (a test keeps the table below and that list the same):

| choice | trajectories | paths |
|---|---|---|
| pid | pid | pid |
| gpi | gpi | none: spline runs become trajectory knots, circles are refused |
| tfl | gpi | tfl (and waypoint runs become paths too) |
| paper (default) | gpi | tfl |
"""

from __future__ import annotations

import enum
import importlib
from collections.abc import Mapping
from dataclasses import dataclass

from quadsitl.control import path_kernels, trajectory_kernels
from quadsitl.control.base import Controller
from quadsitl.control.model import VehicleModel


class RefKind(enum.Enum):
    TRAJECTORY = "trajectory"
    PATH = "path"

    @property
    def plural(self) -> str:
        return "trajectories" if self is RefKind.TRAJECTORY else "paths"


@dataclass(frozen=True, slots=True, kw_only=True)
class ControllerInfo:
    module: str  # exposes make(model, cfg, dt_s) -> Controller
    title: str  # what the vehicle says (STATUSTEXT) when it engages
    flies: frozenset[RefKind]


# The controllers, by name: the one list (the daemon builds each of them).
REGISTRY: dict[str, ControllerInfo] = {
    "pid": ControllerInfo(module="quadsitl.control.pid", title="cascaded PID baseline",
                          flies=frozenset({RefKind.TRAJECTORY, RefKind.PATH})),
    "gpi": ControllerInfo(module="quadsitl.control.gpi", title="GPI trajectory tracking",
                          flies=frozenset({RefKind.TRAJECTORY})),
    "tfl": ControllerInfo(module="quadsitl.control.tfl", title="TFL path following",
                          flies=frozenset({RefKind.PATH})),
}
CONTROLLER_NAMES: tuple[str, ...] = tuple(REGISTRY)

# The controller choices (``mission.mavlink_items.CONTROLLERS``: the controllers' own names
# and "paper"), and which controller each flies per kind of reference.
DEFAULT_CHOICE = "paper"
_CHOICES: dict[str, dict[RefKind, str | None]] = {
    "pid": {RefKind.TRAJECTORY: "pid", RefKind.PATH: "pid"},
    "gpi": {RefKind.TRAJECTORY: "gpi", RefKind.PATH: None},
    "tfl": {RefKind.TRAJECTORY: "gpi", RefKind.PATH: "tfl"},
    "paper": {RefKind.TRAJECTORY: "gpi", RefKind.PATH: "tfl"},
}


class UnknownControllerName(ValueError):
    pass


class ReferenceMismatch(ValueError):
    """A controller was given a kind of reference it cannot fly."""


def controller_for(choice: str, kind: RefKind) -> str | None:
    """The controller that flies ``kind`` under ``choice``; None when the choice has none."""
    try:
        return _CHOICES[choice][kind]
    except KeyError:
        raise UnknownControllerName(
            f"unknown controller choice {choice!r} (known: {', '.join(_CHOICES)})"
        ) from None


def check_flies(name: str, kind: RefKind) -> None:
    """Raise ``ReferenceMismatch`` (with what would fly it) unless ``name`` flies ``kind``."""
    if name not in REGISTRY:
        raise UnknownControllerName(
            f"unknown controller {name!r} (known: {', '.join(REGISTRY)})"
        )
    flies = REGISTRY[name].flies
    if kind not in flies:
        able = [n for n, info in REGISTRY.items() if kind in info.flies]
        raise ReferenceMismatch(
            f"{name} cannot fly a {kind.value} reference (it flies "
            f"{' and '.join(k.plural for k in sorted(flies, key=lambda k: k.value))}); "
            f"a {kind.value} is flown by {' or '.join(able)}"
        )


def resolve_controller(name: str, kind: RefKind) -> str:
    """The controller to fly a ``kind`` reference when told ``name``: a controller's own name
    must fly it (``ReferenceMismatch`` otherwise: TFL is never handed a trajectory, nor GPI
    a path), and the choice ``paper`` picks the paper controller that flies it."""
    if name in REGISTRY:
        check_flies(name, kind)
        return name
    if name == DEFAULT_CHOICE:
        return controller_for(name, kind)  # type: ignore[return-value]  # paper flies both
    raise UnknownControllerName(
        f"unknown controller {name!r} (known: {', '.join(REGISTRY)}, {DEFAULT_CHOICE})"
    )


def make_controller(
    name: str, model: VehicleModel, cfg: Mapping[str, object], dt_s: float
) -> Controller:
    info = REGISTRY.get(name)
    if info is None:
        raise UnknownControllerName(
            f"unknown controller {name!r} (known: {', '.join(REGISTRY)})"
        )
    if RefKind.PATH in info.flies:  # the projection every path follower runs: compiled at set-up
        path_kernels.install()
    if RefKind.TRAJECTORY in info.flies:  # the trajectory sample, likewise
        trajectory_kernels.install()
    module = importlib.import_module(info.module)
    return module.make(model, cfg, dt_s)
