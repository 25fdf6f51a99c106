"""Online dead-zone adaptation in the closed loop, on a simulated unit against its truth.

The closed loop runs in lockstep at 1 ms with a 1 Hz square-wave reference through the
dead-zone (``low_deg`` ↔ ``high_deg``, by default ``SWING_DEG`` either side of the
plate's measured rest; :func:`adapt`), the chosen estimator in
the control law's hook, from the given starting estimates. The truth is the unit's
dead-zone edges at its temperature (they scale with the armature resistance) and its
limp-home position.
``converged_s`` is the time after which every estimate stays within 5 % (edges) and
0.2° (position) to the end of the run (``null`` if it never does);
``edges_converged_s`` the same for the edges alone (the spring torque).

With ``dzpos_from_rest`` the position estimate starts where the plate rests: the motor
is switched off, the plate returns to limp-home on its springs and the primary sensor is
averaged (:func:`measure_rest_position`); that is a measurement on the unit, not its
truth.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from app.experiments.lockstep import OnSample, closed_loop
from core.control import DeadZone
from core.control.factory import make_law
from core.control.law import ControlLaw
from core.estimation import (
    ESTIMATORS,
    KalmanAdaptationConfig,
    KalmanDeadZoneEstimator,
    LyapunovTorqueEstimator,
    RlsTorqueEstimator,
    scaled_models,
)
from core.plant import UnitParams
from hardware.base import LockstepDriver

EDGE_TOL = 0.05
#: the issue's poor starting estimates
POOR_START = DeadZone(1.5, -1.5, 18.5)
DZPOS_TOL_DEG = 0.2
#: rest measurement with the motor off: samples to wait for the plate to settle, then
#: samples averaged (the 2-LSB sensor noise averages to ~0.002 deg over 200)
REST_SETTLE_SAMPLES = 300
REST_AVERAGE_SAMPLES = 200
#: the square wave's half period [samples]: 1 Hz at 1 ms
HALF_PERIOD_SAMPLES = 500
#: the square wave's levels either side of the plate's measured rest [deg], as the
#: commissioning's adaptation swings about its calibrated limp-home: the rests on both
#: sides are as far from limp-home whatever the unit's limp-home, so the edges' bias
#: from a static gain the data sheet has wrong (∝ that distance) is the same on both
SWING_DEG = 3.5


@dataclass(frozen=True)
class AdaptationRun:
    """One adaptation run: final estimates, truth, convergence times, decimated history."""

    estimator: str
    controller: str
    temperature_c: float
    final: DeadZone
    truth: DeadZone
    converged_s: float | None
    edges_converged_s: float | None
    history: list[dict[str, float]] = field(default_factory=list)
    law: Any = None
    estimator_object: Any = None
    initial: DeadZone | None = None

    @property
    def errors_pct(self) -> dict[str, float]:
        return {
            "b_u_v": 100.0 * (self.final.b_u_v / self.truth.b_u_v - 1.0),
            "b_l_v": 100.0 * (self.final.b_l_v / self.truth.b_l_v - 1.0),
        }

    @property
    def dzpos_error_deg(self) -> float:
        return self.final.dzpos_deg - self.truth.dzpos_deg

    def to_dict(self) -> dict[str, Any]:
        return {
            "estimator": self.estimator,
            "controller": self.controller,
            "temperature_c": self.temperature_c,
            "converged_s": self.converged_s,
            "edges_converged_s": self.edges_converged_s,
            "initial": None
            if self.initial is None
            else {
                "b_u_v": self.initial.b_u_v,
                "b_l_v": self.initial.b_l_v,
                "dzpos_deg": self.initial.dzpos_deg,
            },
            "final": {
                "b_u_v": self.final.b_u_v,
                "b_l_v": self.final.b_l_v,
                "dzpos_deg": self.final.dzpos_deg,
            },
            "truth": {
                "b_u_v": self.truth.b_u_v,
                "b_l_v": self.truth.b_l_v,
                "dzpos_deg": self.truth.dzpos_deg,
            },
            "errors_pct": self.errors_pct,
            "dzpos_error_deg": self.dzpos_error_deg,
            "history": self.history,
        }


#: what the adaptation's law and estimator are built on: the type's data sheet, or the
#: simulated unit's own record (a labelled comparison)
ADAPTATION_PHYSICS = ("datasheet", "truth")


def measure_resistance_ohm(driver: LockstepDriver) -> float | None:
    """The armature resistance from holds inside the dead-zone (motor off first, for the
    current sense's zero); None when the unit shows no current to measure it by."""
    from app.experiments.lockstep import Bench
    from app.experiments.measure import MeasurePlan, electrical, rest
    from core.calibration import DATASHEET
    from core.identification.physical import PhysicalFitError

    bench = Bench(driver)
    plan = MeasurePlan()
    try:
        zero = rest(bench, plan)
        fit, _, _ = electrical(bench, plan, DATASHEET, zero)
    except (PhysicalFitError, ValueError, ArithmeticError):
        return None
    return (
        fit.resistance_ohm if np.isfinite(fit.resistance_ohm) and fit.resistance_ohm > 0 else None
    )


def resistance_temperature_c(sheet: UnitParams, resistance_ohm: float | None) -> float:
    """The temperature at which the data sheet's armature has the measured resistance:
    how a law built on the data sheet takes what was measured (its reference
    temperature when nothing was)."""
    if resistance_ohm is None:
        return sheet.reference_temperature_c
    rise = (resistance_ohm / sheet.resistance_ohm - 1.0) / sheet.resistance_tempco_per_k
    return float(np.clip(sheet.reference_temperature_c + rise, -40.0, 120.0))


def true_dead_zone(unit: UnitParams, temperature_c: float) -> DeadZone:
    """The unit's edges at a temperature (∝ R) and its limp-home position."""
    f = unit.resistance_at(temperature_c) / unit.resistance_ohm
    return DeadZone(unit.b_u_v * f, unit.b_l_v * f, unit.limp_home_deg)


def make_estimator(
    kind: str,
    initial: DeadZone,
    unit: UnitParams,
    temperature_c: float,
    kalman_law: str = "9.16",
    *,
    recover_position: bool = False,
) -> Any:
    """An estimator whose side models follow the known temperature (gain ∝ 1/R).

    ``recover_position``: the Kalman estimator recovers from a position estimate off by
    more than its window (:class:`KalmanAdaptationConfig`)."""
    models = scaled_models(unit.resistance_ohm / unit.resistance_at(temperature_c))
    if kind == "kalman":
        cfg = KalmanAdaptationConfig(
            law=kalman_law,
            voltage_limit_v=unit.voltage_limit_v,
            recover_position=recover_position and kalman_law != "9.14",
        )
        return KalmanDeadZoneEstimator(initial, cfg, models=models)
    if kind == "rls":
        return RlsTorqueEstimator(initial, models=models)
    if kind == "lyapunov":
        return LyapunovTorqueEstimator(initial, models=models)
    raise ValueError(f"estimator={kind!r}: use one of {', '.join(ESTIMATORS)}")


def _last_outside(flags: np.ndarray) -> float | None:
    """Time [s] after which ``flags`` (in-tolerance per tick) stays true, else None."""
    if not flags[-1]:
        return None
    bad = np.flatnonzero(~flags)
    return 0.0 if bad.size == 0 else float((bad[-1] + 1) * 1e-3)


def square_wave(
    low_deg: float = 14.0, high_deg: float = 21.0, half_period: int = HALF_PERIOD_SAMPLES
) -> Callable[[int], float]:
    """The reference at sample ``k``: a square wave between ``low_deg`` and ``high_deg``
    (1 Hz at 1 ms, starting low)."""
    return lambda k: low_deg if (k // half_period) % 2 == 0 else high_deg


def adapt(
    driver: LockstepDriver,
    law: ControlLaw,
    estimator: Any,
    samples: int,
    reference: Callable[[int], float] | None = None,
    on_sample: OnSample | None = None,
) -> DeadZone:
    """Adapt the dead-zone online: ``law`` with ``estimator`` in its hook, reset at the
    angle the plate is at, runs ``samples`` with the reference (default: the
    :func:`square_wave` through the dead-zone, so both edges and the position are seen);
    the law is given the measured current. Returns the adapted estimates."""
    law.estimator = estimator
    law.reset(driver.read().sensor1_deg)
    closed_loop(driver, law, reference or square_wave(), samples, on_sample, current=True)
    return estimator.estimate


def measure_rest_position(
    driver: Any,
    settle_samples: int = REST_SETTLE_SAMPLES,
    average_samples: int = REST_AVERAGE_SAMPLES,
) -> float:
    """The plate's rest angle [deg]: motor off, wait, average the primary sensor.

    The driver is left enabled with 0 V commanded, at the rest it measured.
    """
    driver.disable()
    total = 0.0
    for k in range(settle_samples + average_samples):
        if k >= settle_samples:
            total += driver.read().sensor1_deg
        driver.step()
    driver.enable()
    driver.write(0.0)
    return total / average_samples


def run_adaptation(
    unit: UnitParams,
    estimator: str = "kalman",
    initial: DeadZone = POOR_START,
    *,
    duration_s: float = 10.0,
    controller: str = "tuned",
    temperature_c: float = 20.0,
    seed: int = 1,
    kalman_law: str = "9.16",
    low_deg: float | None = None,
    high_deg: float | None = None,
    history_every_s: float = 0.1,
    dzpos_from_rest: bool = False,
    recover_position: bool = False,
    physics: str = "datasheet",
) -> AdaptationRun:
    """Run the closed loop with adaptation in lockstep on a simulated unit.

    The law and the estimator's models come from the unit type's data sheet at its
    reference temperature (what the bench knows of a unit before it is commissioned);
    ``physics="truth"`` builds them on the simulated unit's own record at its true
    temperature instead, a labelled comparison. The truth always scores the estimates.

    With ``dzpos_from_rest`` the starting position estimate is the measured rest angle
    (:func:`measure_rest_position`, before the loop starts) instead of
    ``initial.dzpos_deg``; without ``low_deg`` and ``high_deg`` the square wave swings
    ``SWING_DEG`` either side of that rest (measured then in any case). The rest
    measurement's time is not counted in the run.
    """
    from core.plant.datasheet import type_datasheet
    from hardware.simulated import SimulatedThrottle

    if physics not in ADAPTATION_PHYSICS:
        raise ValueError(f"physics={physics!r}: use one of {', '.join(ADAPTATION_PHYSICS)}")
    driver = SimulatedThrottle(unit, seed=seed, temperature_c=temperature_c)
    levels_from_rest = low_deg is None or high_deg is None
    rest = measure_rest_position(driver) if dzpos_from_rest or levels_from_rest else 0.0
    if dzpos_from_rest:
        initial = DeadZone(initial.b_u_v, initial.b_l_v, rest)
    if levels_from_rest:
        low_deg, high_deg = rest - SWING_DEG, rest + SWING_DEG
    assert low_deg is not None and high_deg is not None
    if physics == "truth":
        known, known_c = unit, temperature_c
    else:
        known = type_datasheet()
        known_c = resistance_temperature_c(known, measure_resistance_ohm(driver))
    est = make_estimator(
        estimator, initial, known, known_c, kalman_law, recover_position=recover_position
    )
    law = make_law(controller, known, initial, temperature_c=known_c)
    truth = true_dead_zone(unit, temperature_c)
    n = round(duration_s * 1000)
    every = max(1, round(history_every_s * 1000))
    ok_edges = np.zeros(n, dtype=bool)
    ok_all = np.zeros(n, dtype=bool)
    history: list[dict[str, float]] = []

    def check(k: int, _sample: object, _applied: float) -> None:
        bu, bl, dz = est.b_u, est.b_l, est.dzpos
        e = abs(bu / truth.b_u_v - 1) <= EDGE_TOL and abs(bl / truth.b_l_v - 1) <= EDGE_TOL
        ok_edges[k] = e
        ok_all[k] = e and abs(dz - truth.dzpos_deg) <= DZPOS_TOL_DEG
        if (k + 1) % every == 0:
            history.append({"t_s": (k + 1) * 1e-3, "b_u_v": bu, "b_l_v": bl, "dzpos_deg": dz})

    final = adapt(driver, law, est, n, square_wave(low_deg, high_deg), check)
    return AdaptationRun(
        estimator,
        controller,
        temperature_c,
        final,
        truth,
        _last_outside(ok_all),
        _last_outside(ok_edges),
        history,
        law,
        est,
        initial,
    )
