"""The one list of controllers and the controller choices numbered on the wire agree."""

from __future__ import annotations

import pytest

from mission.mavlink_items import CONTROLLERS
from quadsitl.control import registry
from quadsitl.control.registry import REGISTRY, RefKind, controller_for


def test_every_wire_choice_is_tabled_and_every_controller_is_a_choice() -> None:
    assert tuple(registry._CHOICES) == CONTROLLERS
    assert set(REGISTRY) <= set(CONTROLLERS)
    assert registry.DEFAULT_CHOICE in CONTROLLERS


@pytest.mark.parametrize("choice", CONTROLLERS)
@pytest.mark.parametrize("kind", list(RefKind))
def test_a_choice_names_only_controllers_that_fly_the_kind(choice: str, kind: RefKind) -> None:
    name = controller_for(choice, kind)
    assert name is None or kind in REGISTRY[name].flies
