"""SPEC §6: a reference in the guard band around the dead-zone is refused (or staged) by the
law, through the runtime's command path, without faulting or stopping the loop."""

from __future__ import annotations

import pytest

from app.runtime import LawSpec, RuntimeCommandError, UnitRuntime
from tests.app.runtime.conftest import lockstep_config


def _law(guard_mode: str) -> LawSpec:
    return LawSpec("app.services.laws:unit_law", {"controller": "thesis", "guard_mode": guard_mode})


def test_refused_reference_in_the_guard_band_leaves_the_loop_running() -> None:
    with UnitRuntime(lockstep_config(law=_law("refuse")), name="guard") as rt:
        rt.set_mode("closed_loop")
        rt.set_reference(25.0)
        rt.run_ticks(300)
        with pytest.raises(RuntimeCommandError, match="guard band"):
            rt.set_reference(17.7)  # 0.2° from the dead-zone at 17.5°
        with pytest.raises(RuntimeCommandError, match="outside"):
            rt.set_reference(120.0)
        rt.run_ticks(300)
        status = rt.status()
        assert status["mode"] == "closed_loop" and not status["faults"]
        assert status["reference_deg"] == pytest.approx(25.0)


def test_two_stage_mode_accepts_the_reference_and_stages_it() -> None:
    with UnitRuntime(lockstep_config(law=_law("two-stage")), name="guard2") as rt:
        rt.set_mode("closed_loop")
        rt.set_reference(25.0)
        rt.run_ticks(300)
        rt.set_reference(17.7)  # accepted: approached via 18.5°, then the final small step
        rt.run_ticks(1500)
        records, _, _ = rt.reader().read_since(0)
        assert abs(float(records["sensor1_deg"][-1]) - 17.7) < 0.5
        assert not rt.status()["faults"]
