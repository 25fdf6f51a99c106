"""``adaptation``: online dead-zone adaptation (thesis §9.5) in closed loop on a simulator
of the unit, from given starting estimates.

The loop runs at 1 ms in lockstep with a 1 Hz square-wave reference 3.5° either side of
the starting limp-home estimate (through the dead-zone, so both edges and the position
are excited) and the chosen estimator in the control law's hook. The law and the
estimator's side models come from the unit type's data (the simulator's own parameters
drive only the simulated plate). The metrics hold the estimates' history every
``history_every_s`` (b_u, b_l, position against time in seconds), the time after which
they stay near their final values, and — labelled as the simulator's truth, for the
dashboard's comparison only — the simulated unit's true edges and position. The result
is the converged estimates as the dead-zone and the adaptation's starting estimates.
"""

from __future__ import annotations

from typing import Any, Literal

import numpy as np
from pydantic import Field, model_validator

from app.jobs.base import JobContext, JobInputs, JobKind, JobOutcome, UnitInfo
from app.jobs.base import json_clean as clean
from app.jobs.driving import JobDriver
from app.store import Conflict

#: content's estimator names for the command's
CONTENT_ESTIMATOR = {"kalman": "observer", "rls": "rls", "lyapunov": "lyapunov"}
#: "settled": every estimate stays this close to its final value (edges relative, position)
SETTLE_EDGE_REL = 0.02
SETTLE_POS_DEG = 0.1


class AdaptationInputs(JobInputs):
    estimator: Literal["kalman", "rls", "lyapunov"] = Field(
        default="kalman", description="Kalman (thesis eq. 9.16), RLS or Lyapunov estimator"
    )
    controller: Literal["thesis", "tuned"] = "tuned"
    initial_b_u_v: float = Field(default=1.5, gt=0.0, le=12.0, description="starting b_u [V]")
    initial_b_l_v: float = Field(default=-1.5, ge=-12.0, lt=0.0, description="starting b_l [V]")
    initial_dzpos_deg: float = Field(
        default=18.5, gt=5.0, lt=40.0, description="starting limp-home position [deg]"
    )
    duration_s: float = Field(default=10.0, ge=0.5, le=120.0, description="run time [s]")
    history_every_s: float = Field(default=0.05, ge=0.005, le=1.0)
    seed: int | None = Field(default=None, ge=0, le=2**31 - 1, description="simulator seed")

    @model_validator(mode="after")
    def _history_fits(self) -> AdaptationInputs:
        if self.history_every_s > self.duration_s:
            raise ValueError("history_every_s must not exceed duration_s")
        return self


def _prepare(app: Any, unit: UnitInfo, inputs: AdaptationInputs) -> None:
    if not unit.simulated:
        raise Conflict(
            f"unit {unit.id} is a {unit.connection_kind} unit; the adaptation job runs on a "
            "simulator of the unit and needs a simulated unit"
        )


def _settled_s(history: list[dict[str, float]]) -> float | None:
    """Time after which every estimate stays near its final value (None: never)."""
    if len(history) < 2:
        return None
    last = history[-1]
    ok = np.array(
        [
            abs(h["b_u_v"] / last["b_u_v"] - 1) <= SETTLE_EDGE_REL
            and abs(h["b_l_v"] / last["b_l_v"] - 1) <= SETTLE_EDGE_REL
            and abs(h["dzpos_deg"] - last["dzpos_deg"]) <= SETTLE_POS_DEG
            for h in history
        ]
    )
    bad = np.flatnonzero(~ok)
    return history[0]["t_s"] if bad.size == 0 else history[int(bad[-1]) + 1]["t_s"]


def run_adaptation_job(job: JobContext, inputs: AdaptationInputs) -> JobOutcome:
    from app.experiments.adaptation import (
        SWING_DEG,
        adapt,
        make_estimator,
        measure_resistance_ohm,
        resistance_temperature_c,
        square_wave,
        true_dead_zone,
    )
    from core.control import DeadZone
    from core.control.factory import make_law
    from core.plant.datasheet import type_datasheet
    from hardware.simulated import SimulatedThrottle

    unit = job.unit
    temperature_c = unit.temperature_c  # the simulator's setting, not the law's
    sheet = type_datasheet()
    initial = DeadZone(inputs.initial_b_u_v, inputs.initial_b_l_v, inputs.initial_dzpos_deg)
    seed = unit.seed if inputs.seed is None else inputs.seed
    sim = SimulatedThrottle(unit.address, seed=seed, temperature_c=temperature_c)
    sim.enable()
    # the law and the estimator know the type's data sheet, at the armature resistance
    # measured on the unit first
    known_c = resistance_temperature_c(sheet, measure_resistance_ohm(sim))
    est = make_estimator(inputs.estimator, initial, sheet, known_c)
    law = make_law(inputs.controller, sheet, initial, temperature_c=known_c)
    n = round(inputs.duration_s * 1000)
    driver = JobDriver(sim, job, expected_samples=n)
    job.progress(0.0, force=True)
    low = inputs.initial_dzpos_deg - SWING_DEG
    high = inputs.initial_dzpos_deg + SWING_DEG
    every = max(1, round(inputs.history_every_s * 1000))
    history: list[dict[str, float]] = []
    reference = np.empty(n)
    wave = square_wave(low, high)

    def keep(k: int, _sample: object, _applied: float) -> None:
        reference[k] = wave(k)
        if (k + 1) % every == 0:
            history.append(
                {"t_s": (k + 1) * 1e-3, "b_u_v": est.b_u, "b_l_v": est.b_l, "dzpos_deg": est.dzpos}
            )

    final = adapt(driver, law, est, n, wave, keep)
    truth = true_dead_zone(sim.unit, temperature_c)  # labelled comparison only
    sim.close()
    metrics = clean(
        {
            "estimator": inputs.estimator,
            "controller": inputs.controller,
            "duration_s": inputs.duration_s,
            "initial": {
                "b_u_v": initial.b_u_v,
                "b_l_v": initial.b_l_v,
                "dzpos_deg": initial.dzpos_deg,
            },
            "final": {"b_u_v": final.b_u_v, "b_l_v": final.b_l_v, "dzpos_deg": final.dzpos_deg},
            "settled_s": _settled_s(history),
            "history": history,
            "simulator_truth": {
                "b_u_v": truth.b_u_v,
                "b_l_v": truth.b_l_v,
                "dzpos_deg": truth.dzpos_deg,
            },
        }
    )
    fragment = clean(
        {
            "dead_zone": {
                "b_u_v": final.b_u_v,
                "b_l_v": final.b_l_v,
                "limp_home_deg": final.dzpos_deg,
            },
            "adaptation": {
                "estimator": CONTENT_ESTIMATOR[inputs.estimator],
                "initial": {
                    "b_u_v": final.b_u_v,
                    "b_l_v": final.b_l_v,
                    "dzpos_deg": final.dzpos_deg,
                },
            },
        }
    )
    job.progress(100.0, force=True)
    trace = driver.trace(
        comment=f"{inputs.estimator} adaptation on a simulator of unit {unit.serial}",
        reference_deg=reference[: driver.samples],
    )
    return JobOutcome(metrics=metrics, result=fragment, trace=trace)


KIND = JobKind(
    name="adaptation",
    summary="online dead-zone adaptation (Kalman, RLS or Lyapunov) in closed loop (simulator)",
    inputs=AdaptationInputs,
    run=run_adaptation_job,
    prepare=_prepare,
    target="simulated",
)
