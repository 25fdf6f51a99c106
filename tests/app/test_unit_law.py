"""The runtime's law factory (app.services.laws.unit_law) for every named controller."""

import math

import pytest

from app.services.laws import unit_law
from core.control.factory import CONTROLLERS
from core.control.law import ReferenceError_


@pytest.mark.parametrize("controller", CONTROLLERS)
def test_every_controller_takes_a_guard_mode_override(controller: str) -> None:
    law = unit_law("nominal", controller, guard_mode="refuse")
    assert law.config.guard_mode == "refuse"
    with pytest.raises(ReferenceError_, match="guard band"):
        law.check_reference(17.6)  # within ±0.5° of the nominal dead-zone at 17.5°
    law.check_reference(25.0)
    assert math.isfinite(law.update(17.5, 25.0))  # the overridden law still ticks


def test_the_measured_current_law_is_offered_to_the_runtime() -> None:
    assert unit_law("nominal", "tuned-current").measures_current
    assert not unit_law("nominal", "tuned").measures_current
