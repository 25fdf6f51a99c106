"""Commissioning: one procedure from a unit on the bench to a proposed parameter set.

Stages (each timed in unit time and CPU time): start-up calibration (sensor scaling,
stops, limp-home, dead-zone edges), rest (the current sense's zero), the armature's R
and L and the overlap band from holds inside the dead-zone, per side a sweep (the static
map) and steps (friction, damping, inertia), the back-EMF (motor constant); the design
of the law from that physical model; online adaptation of the dead-zone in the closed
loop; then a verification battery of the law rebuilt from the set's content alone.

Nothing here reads the simulator: the procedure sees the unit only through a lockstep
:class:`hardware.base.ThrottleDriver` (``read``/``write``/``step``).
"""

from __future__ import annotations

import time
from collections.abc import Callable, Mapping
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from app.experiments.adaptation import SWING_DEG, square_wave
from app.experiments.adaptation import adapt as adapt_online
from app.experiments.battery import run_battery
from app.experiments.calibration import calibrate, play
from app.experiments.lockstep import Bench, StageTime
from app.experiments.measure import MeasurePlan, PhysicalMeasurement, measure_physics
from core.battery import BatteryResult
from core.calibration import CalibrationError, DeadZoneEstimate, SensorScaling
from core.control import DeadZone
from core.control.inverse import InverseModel
from core.control.law import ControlLaw
from core.control.spec import (
    LINEARISATION_OFFSET_DEG,
    law_from_content,
    linearize,
    physical_model_from_content,
    physical_model_to_content,
    preset_defaults,
)
from core.identification.physical import SideFit
from hardware.base import LockstepDriver

#: the data sheet's armature resistance [Ω] at which the thesis' observer models hold
DATASHEET_RESISTANCE_OHM = 2.2
#: motor off before the scaling when the controller method failed [samples]
SCALING_REST_SAMPLES = 500
#: copper's temperature coefficient (data sheet) [1/K]
COPPER_TEMPCO_PER_K = 0.0039


@dataclass(frozen=True)
class CommissionPlan:
    """What the procedure does besides measuring (see :class:`MeasurePlan`)."""

    controller: str = "tuned-current"
    measure: MeasurePlan = field(default_factory=MeasurePlan)
    adapt_s: float = 10.0
    #: the adaptation's square wave swings this far either side of limp-home [deg]
    adapt_swing_deg: float = SWING_DEG
    verify: bool = True
    current_noise_a: float = 0.01
    guard_band_deg: float = 0.0


@dataclass
class CommissioningResult:
    content: dict[str, Any]
    stages: list[StageTime]
    unit_time_s: float
    battery: BatteryResult | None
    measurement: PhysicalMeasurement

    def to_dict(self) -> dict[str, Any]:
        battery = None
        if self.battery is not None:
            battery = {
                "passed": self.battery.passed,
                "total": self.battery.total,
                "steps": [s.to_dict() for s in self.battery.steps],
            }
        return {
            "content": self.content,
            "stages": [s.to_dict() for s in self.stages],
            "unit_time_s": self.unit_time_s,
            "battery": battery,
        }


def _holding_at_limp_home(fit: SideFit) -> float:
    """The static map's holding voltage extrapolated to offset 0 (the spring's preload)."""
    k, s = np.asarray(fit.offsets_deg), np.asarray(fit.static_v)
    return float(s[0] - (s[1] - s[0]) / (k[1] - k[0]) * k[0])


def edges_from_static_map(est: DeadZoneEstimate, m: PhysicalMeasurement) -> DeadZoneEstimate:
    """The dead-zone edges as the static map's preloads (limp-home from the rest)."""
    from dataclasses import replace

    return replace(
        est,
        b_u_v=_holding_at_limp_home(m.sides["above"]),
        b_l_v=-_holding_at_limp_home(m.sides["below"]),
        limp_home_deg=m.rest.angle_deg,
    )


def _rise_table(fit: SideFit) -> tuple[tuple[float, ...], tuple[float, ...]]:
    """The static map beyond the edge as the inverse model's rise: 0 at offset 0."""
    k = np.asarray(fit.offsets_deg)
    s = np.asarray(fit.static_v)
    at_zero = _holding_at_limp_home(fit)
    rise = np.maximum.accumulate(np.maximum(s - at_zero, 0.0))
    return (0.0, *(float(x) for x in k)), (0.0, *(float(x) for x in rise))


def inverse_model(m: PhysicalMeasurement) -> InverseModel:
    """The feed-forward's physical model from what the experiments measured."""
    r, km = m.electrical.resistance_ohm, m.torque_constant_nm_per_a
    above, below = m.sides["above"], m.sides["below"]
    j_v = above.inertia_v_s2_per_rad  # one plate (the below fit shares it)
    ua, uv = _rise_table(above)
    la, lv = _rise_table(below)
    return InverseModel(
        inertia_kgm2=j_v * km / r,
        torque_constant_nm_per_a=km,
        resistance_ohm=r,
        inductance_h=m.electrical.inductance_h,
        damping_above_nms=max(above.damping_v_s_per_rad, 0.0) * km / r,
        damping_below_nms=max(below.damping_v_s_per_rad, 0.0) * km / r,
        friction_above_v=max(above.friction_v, 0.0),
        friction_below_v=max(below.friction_v, 0.0),
        overlap_half_deg=max(m.band_half_deg, 0.05),
        rise_above_deg=ua,
        rise_above_v=uv,
        rise_below_deg=la,
        rise_below_v=lv,
    )


def _sensor_section(sc: SensorScaling, limp_home_deg: float) -> dict[str, Any]:
    lower_deg, upper_deg = -0.5, 90.0
    return {
        "primary_deg_per_v": sc.scale_deg_per_v,
        "primary_offset_deg": lower_deg - sc.scale_deg_per_v * sc.lower_v,
        "redundant_deg_per_v": sc.redundant_scale_deg_per_v,
        "redundant_offset_deg": lower_deg - sc.redundant_scale_deg_per_v * sc.redundant_lower_v,
        "lower_stop_deg": lower_deg,
        "upper_stop_deg": upper_deg,
        "limp_home_deg": limp_home_deg,
    }


def _model_section(inv: InverseModel, side: str) -> dict[str, Any]:
    m = linearize(inv, side, LINEARISATION_OFFSET_DEG, 1e-3)
    return {
        "A": m.A.tolist(),
        "B": m.B.tolist(),
        "C": m.C.tolist(),
        "D": [[float(np.ravel(m.D)[0])]],
        "period_s": m.h_s,
        "source": "physical model linearised "
        f"{LINEARISATION_OFFSET_DEG:g} deg {side} the dead-zone",
    }


def build_content(
    plan: CommissionPlan,
    est: DeadZoneEstimate,
    scaling: SensorScaling,
    m: PhysicalMeasurement,
    saturation_v: float,
) -> dict[str, Any]:
    """A complete parameter-set content from the measurements."""
    inv = inverse_model(m)
    settings, weights = preset_defaults(plan.controller)
    # the observer's current noise: the design value, or what the unit showed at rest
    current_noise = max(plan.current_noise_a, m.rest.current_noise_a)
    if plan.controller != "tuned-current":
        current_noise = 0.0
    content: dict[str, Any] = {
        "sensor_calibration": _sensor_section(scaling, est.limp_home_deg),
        "dead_zone": {
            "b_u_v": est.b_u_v,
            "b_l_v": est.b_l_v,
            "limp_home_deg": est.limp_home_deg,
            "overlap_band_deg": max(m.band_half_deg, 0.05),
            "guard_band_deg": plan.guard_band_deg,
        },
        "physical_model": {
            **physical_model_to_content(inv, current_noise),
            "resistance_reference": "as measured at commissioning",
            "resistance_tempco_per_k": COPPER_TEMPCO_PER_K,
            "current_offset_a": m.rest.current_a,
        },
        "plant_models": {side: _model_section(inv, side) for side in ("above", "below")},
        "controller": {
            "preset": plan.controller,
            "saturation_v": saturation_v,
            "compensation": {"mode": "hard", "softening_v": 0.0},
            "design": {"linearisation_offset_deg": LINEARISATION_OFFSET_DEG, "weights": weights},
            "settings": {k: v for k, v in settings.items() if k != "voltage_limit_v"},
        },
        "adaptation": {"estimator": "observer", "law": "9.16"},
        "evidence": {},
    }
    law = law_from_content(content)
    content["controller"]["gains"] = {
        side: {
            "state_feedback_gain": np.ravel(d.L).tolist(),
            "observer_gain": np.ravel(d.K).tolist(),
        }
        for side, d in (("above", law.above), ("below", law.below))
    }
    return content


def content_estimator(content: Mapping[str, Any], law: ControlLaw) -> Any:
    """The Kalman dead-zone adaptation (eq. 9.16) for a law built from ``content``,
    starting at the law's edges: its side models are the data sheet's at the set's R
    (it then takes each side's static gain from the law's models, at the R the law
    follows from the edges when it does)."""
    from core.estimation import KalmanAdaptationConfig, KalmanDeadZoneEstimator
    from core.estimation.models import scaled_models

    r = physical_model_from_content(content).resistance_ohm
    cfg = KalmanAdaptationConfig(
        law="9.16",
        voltage_limit_v=law.config.voltage_limit_v,
        follow_law_resistance=law.config.track_resistance_from_edges,
    )
    models = scaled_models(DATASHEET_RESISTANCE_OHM / r)
    return KalmanDeadZoneEstimator(law.dead_zone, cfg, models=models)


def adapt_law(
    driver: LockstepDriver,
    law: ControlLaw,
    content: Mapping[str, Any],
    adapt_s: float,
    swing_deg: float,
) -> DeadZone:
    """Kalman adaptation (eq. 9.16, :func:`content_estimator`) in ``law``'s hook, where
    it stays, for ``adapt_s`` of a square wave ``swing_deg`` either side of the law's
    limp-home; returns the adapted estimates."""
    start = law.dead_zone
    wave = square_wave(start.dzpos_deg - swing_deg, start.dzpos_deg + swing_deg)
    est = content_estimator(content, law)
    return adapt_online(driver, law, est, round(adapt_s * 1000), wave)


def adapt(bench: Bench, content: dict[str, Any], plan: CommissionPlan) -> DeadZone:
    """The commissioning's adaptation stage: the law of ``content`` adapts its edges
    about the calibrated limp-home; returns the adapted estimates."""
    law = law_from_content(content)
    return adapt_law(bench.driver, law, content, plan.adapt_s, plan.adapt_swing_deg)


def adapted_battery(
    driver: LockstepDriver,
    content: Mapping[str, Any],
    plan: CommissionPlan | None = None,
    *,
    keep_adapting: bool = True,
) -> tuple[ControlLaw, BatteryResult]:
    """A set run as a unit runs it with its adaptation on: the law of ``content``
    adapts (``plan``'s time and swing) and then runs the battery with the adaptation
    still in its hook, or (``keep_adapting=False``) with the adapted edges and the
    resistance it took frozen (the law then holds and knocks below the dead-zone,
    which it does not while an estimator adapts). Returns the law and the battery."""
    plan = plan or CommissionPlan()
    law = law_from_content(content)
    adapt_law(driver, law, content, plan.adapt_s, plan.adapt_swing_deg)
    if not keep_adapting:
        law.estimator = None
    return law, run_battery(driver, law)


def _scaling_only(bench: Bench) -> tuple[DeadZoneEstimate, SensorScaling]:
    """The sensor scaling and the stops alone, after the plate has come back to rest;
    the edges start from the data sheet (the static map replaces them)."""
    from core.calibration import DATASHEET, ScalingPlan, analyse_scaling

    bench.hold(0.0, SCALING_REST_SAMPLES)
    plan = ScalingPlan()
    scaling = analyse_scaling(play(bench.driver, plan.experiment()), plan)
    return DATASHEET, scaling


def commission(
    driver: LockstepDriver,
    plan: CommissionPlan | None = None,
    *,
    on_stage: Callable[[str], None] | None = None,
    **options: Any,
) -> CommissioningResult:
    """Commission the unit behind ``driver`` (lockstep) into a proposed set's content.

    ``options`` override :class:`CommissionPlan` fields (e.g. ``adapt_s=0``,
    ``verify=False``, ``controller="tuned"``); ``on_stage`` is told each stage's name as
    it begins (progress reports).
    """
    from dataclasses import replace

    plan = replace(plan or CommissionPlan(), **options)
    bench = Bench(driver, on_stage=on_stage)
    bench.begin("calibration")
    method, note = "controller", None
    try:
        cal = calibrate(bench.driver, "controller")
    except CalibrationError as exc:
        # e.g. a coarse current signal (the CAN frame's 2 mA steps) defeats the sweep's
        # back-EMF analysis: the step method gives scaling and limp-home, and the edges
        # come from the static map the physical measurement takes anyway
        method, note = "scaling only", f"controller method failed: {exc}"
        start, scaling = _scaling_only(bench)
    else:
        start, scaling = cal.estimate, cal.scaling
    m = measure_physics(bench, start, plan.measure)
    est = start if note is None else edges_from_static_map(start, m)
    t0 = time.process_time()
    if on_stage is not None:
        on_stage("design")
    content = build_content(plan, est, scaling, m, plan.measure.voltage_limit_v)
    content["evidence"]["calibration"] = {"method": method, "note": note}
    bench.stages.append(StageTime("design", 0.0, time.process_time() - t0))
    if plan.adapt_s > 0:
        bench.begin("adaptation")
        dz = adapt(bench, content, plan)
        content["dead_zone"].update(
            {"b_u_v": dz.b_u_v, "b_l_v": dz.b_l_v, "limp_home_deg": dz.dzpos_deg}
        )
        bench.end()
        content["adaptation"]["converged_from"] = {
            "b_u_v": est.b_u_v,
            "b_l_v": est.b_l_v,
            "limp_home_deg": est.limp_home_deg,
        }
        if plan.controller == "tuned":
            # the edges are now adapted at the set's R: against them, the adaptation's
            # edges on a later run measure R (the angle-only law has no current for it)
            content["controller"]["settings"]["track_resistance_from_edges"] = True
    unit_time = bench.samples * bench.h_s
    battery = None
    if plan.verify:
        bench.begin("verification battery")
        battery = run_battery(bench.driver, law_from_content(content))
        bench.end()
        content["evidence"]["battery"] = {
            "passed": battery.passed,
            "total": battery.total,
            "failing": [
                f"{s.from_deg:g}->{s.to_deg:g}: " + ", ".join(f.item for f in s.metrics.fails)
                for s in battery.steps
                if not s.metrics.passed
            ],
        }
    return CommissioningResult(content, bench.stages, unit_time, battery, m)
