"""One campaign pair: a unit at a temperature, dead-zone estimates, then the whole battery.

Physics (``physics``): ``measured`` (the default) commissions each pair from scratch
(:func:`app.experiments.commission`: calibration, the physical model measured on the
unit, adaptation) and runs the battery on the law rebuilt from the commissioned set's
content, which knows the unit only through what was measured; ``truth`` is the labelled
comparison: the law designed on the unit's true physics at its true temperature, with
dead-zone estimates as below.

Dead-zone estimates under ``truth`` physics (``dead_zone``):

* ``truth`` — the unit's true edges scaled with the armature resistance at the
  temperature and its true limp-home position (what ``throttlelab battery`` uses);
* ``calibration`` — the start-up calibration (:func:`app.experiments.calibration.calibrate`,
  the "controller" method) played on the same simulated unit before the battery. If
  its analysis fails, the pair falls back to the truth and says so in
  ``dead_zone_source`` and ``calibration_error``;
* ``adapted`` — what a unit on the line goes through: start-up calibration, then
  ``ADAPT_S`` of Kalman adaptation (eq. 9.16) in the closed loop with a square wave
  through the dead-zone (``adaptation.SWING_DEG`` either side of the limp-home position the
  adaptation starts from, so both crossings are alike), starting from the calibration
  (or, if it failed, from the data-sheet values), all on the same simulated unit; the
  battery then runs on a fresh law with the adapted estimates (what an approved
  parameter set holds).

The result is a plain dict (JSON-ready, cheap to pickle back from a worker).
"""

from __future__ import annotations

import time
from dataclasses import dataclass
from typing import Any

from app.experiments import commission
from app.experiments.adaptation import SWING_DEG, adapt, make_estimator, square_wave
from app.experiments.battery import run_battery
from app.experiments.calibration import calibrate
from core.battery import BATTERY
from core.calibration.estimates import DATASHEET
from core.control import DeadZone
from core.control.factory import make_law
from core.metrics import ITEMS
from core.plant import UnitParams, draw_unit
from hardware.simulated import SimulatedThrottle

DEAD_ZONE_SOURCES = ("truth", "calibration", "adapted")
PHYSICS = ("measured", "truth")
#: seconds of online adaptation per pair: the time the adaptation is given to converge
#: from poor start values
ADAPT_S = 10.0


@dataclass(frozen=True)
class PairTask:
    """Everything a worker needs to run one pair (picklable, deterministic)."""

    unit_seed: int
    unit_index: int
    temperature_c: float
    noise_seed: int
    controller: str = "tuned-current"
    dead_zone: str = "truth"
    physics: str = "measured"
    family: str | None = None  # a plant family (core.plant.variants); None: the spread


def truth_dead_zone(unit: UnitParams, temperature_c: float) -> DeadZone:
    """True edges (scaled with the armature resistance) and limp-home position."""
    scale = unit.resistance_at(temperature_c) / unit.resistance_ohm
    return DeadZone(unit.b_u_v * scale, unit.b_l_v * scale, unit.limp_home_deg)


def _calibrated(driver: SimulatedThrottle) -> tuple[DeadZone | None, str | None]:
    try:
        est = calibrate(driver, "controller").estimate
    except (ValueError, ArithmeticError) as exc:
        return None, f"{type(exc).__name__}: {exc}"
    return DeadZone(est.b_u_v, est.b_l_v, est.limp_home_deg), None


def _adapted(
    driver: SimulatedThrottle, unit: UnitParams, task: PairTask, start: DeadZone
) -> DeadZone:
    est = make_estimator("kalman", start, unit, task.temperature_c, "9.16")
    law = make_law(task.controller, unit, start, temperature_c=task.temperature_c)
    centre = start.dzpos_deg
    wave = square_wave(centre - SWING_DEG, centre + SWING_DEG)
    return adapt(driver, law, est, round(ADAPT_S * 1000), wave)


def _commissioned(driver: SimulatedThrottle, task: PairTask) -> tuple[Any, dict[str, Any]]:
    """The law of a set commissioned on the driver (or ``None``) and what to record."""
    from core.calibration import CalibrationError
    from core.control.spec import law_from_content

    try:
        result = commission(driver, controller=task.controller, verify=False)
    except (CalibrationError, ValueError, ArithmeticError) as exc:
        return None, {"commissioning_error": f"{type(exc).__name__}: {exc}"}
    dz = result.content["dead_zone"]
    info = {
        "commissioning_unit_time_s": result.unit_time_s,
        "dead_zone": {"b_u_v": dz["b_u_v"], "b_l_v": dz["b_l_v"], "dzpos_deg": dz["limp_home_deg"]},
    }
    return law_from_content(result.content), info


def _failed_record(unit: UnitParams, task: PairTask, info: dict[str, Any]) -> dict[str, Any]:
    """A pair whose commissioning failed: it fails every step."""
    return {
        "unit": unit.serial,
        "unit_index": task.unit_index,
        "temperature_c": task.temperature_c,
        "controller": task.controller,
        "physics": task.physics,
        "dead_zone_source": "commissioning failed",
        "calibration_error": info.get("commissioning_error"),
        "adaptation": "none",
        **info,
        "passed_steps": 0,
        "total_steps": len(BATTERY),
        "passed": False,
        "items": dict.fromkeys(ITEMS, False),
        "groups": {g: False for g in sorted({s[0] for s in BATTERY})},
        "steps": [
            {
                "group": g,
                "from_deg": a,
                "to_deg": b,
                "passed": False,
                "fails": [{"item": "commissioning", "value": 0.0, "limit": 0.0, "unit": ""}],
            }
            for g, a, b in BATTERY
        ],
    }


def _unit(task: PairTask) -> UnitParams:
    """The simulated unit of the pair: the simulator's set-up (its laws never see it)."""
    if task.family is None:
        return draw_unit(task.unit_seed, task.unit_index)
    from core.plant.variants import draw_variant

    return draw_variant(task.family, task.unit_seed, task.unit_index)


def run_pair(task: PairTask) -> dict[str, Any]:
    """Run one pair and return its result record."""
    t0 = time.perf_counter()
    unit = _unit(task)
    driver = SimulatedThrottle(unit, seed=task.noise_seed, temperature_c=task.temperature_c)
    if task.physics == "measured":
        law, info = _commissioned(driver, task)
        if law is None:
            record = _failed_record(unit, task, info)
            record["run_s"] = time.perf_counter() - t0
            return record
        return _record(unit, task, law, driver, "commissioning", None, "kalman 9.16", info, t0)
    source, error = "truth", None
    dz = truth_dead_zone(unit, task.temperature_c)
    adaptation = "none"
    found: DeadZone | None = None
    if task.dead_zone in ("calibration", "adapted"):
        found, error = _calibrated(driver)
        if found is not None:
            dz, source = found, "calibration"
    if task.dead_zone == "adapted":
        if found is None:
            ds = DATASHEET
            dz, source = DeadZone(ds.b_u_v, ds.b_l_v, ds.limp_home_deg), "datasheet"
        dz = _adapted(driver, unit, task, dz)
        source += "+adaptation"
        adaptation = f"kalman 9.16, {ADAPT_S:g} s"
    law = make_law(task.controller, unit, dz, temperature_c=task.temperature_c)
    info = {"dead_zone": {"b_u_v": dz.b_u_v, "b_l_v": dz.b_l_v, "dzpos_deg": dz.dzpos_deg}}
    return _record(unit, task, law, driver, source, error, adaptation, info, t0)


def _record(
    unit: UnitParams,
    task: PairTask,
    law: Any,
    driver: SimulatedThrottle,
    source: str,
    error: str | None,
    adaptation: str,
    info: dict[str, Any],
    t0: float,
) -> dict[str, Any]:
    """The battery on ``law`` and the pair's record."""
    result = run_battery(driver, law)
    steps = []
    for s in result.steps:
        steps.append(
            {
                "group": s.group,
                "from_deg": s.from_deg,
                "to_deg": s.to_deg,
                "passed": s.metrics.passed,
                "fails": [
                    {"item": f.item, "value": f.value, "limit": f.limit, "unit": f.unit}
                    for f in s.metrics.fails
                ],
            }
        )
    # ITEMS are "delay_ms", …; the pass flags "delay_ok", …
    items = {
        item: all(getattr(s.metrics, item.rsplit("_", 1)[0] + "_ok") for s in result.steps)
        for item in ITEMS
    }
    groups = sorted({s.group for s in result.steps})
    return {
        "unit": unit.serial,
        "unit_index": task.unit_index,
        "temperature_c": task.temperature_c,
        "controller": task.controller,
        "physics": task.physics,
        "dead_zone_source": source,
        "calibration_error": error,
        "adaptation": adaptation,
        **info,
        # the truth, for the labelled comparison only
        "true_limp_home_deg": unit.limp_home_deg,
        "passed_steps": result.passed,
        "total_steps": result.total,
        "passed": result.passed == result.total,
        "items": items,
        "groups": {g: result.group_passed(g) for g in groups},
        "steps": steps,
        "run_s": time.perf_counter() - t0,
    }
