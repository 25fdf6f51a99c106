"""Named controllers built for a unit: the thesis' design and ThrottleLab's own.

``thesis``: the Appendix A models and weights (thesis §13) with hard compensation, the
compensation softened over 3 samples and the overlapping-spring fix — its best result
(Table 8).

``tuned``: two-degree-of-freedom tracking (:mod:`core.control.trajectory`). Each
reference step becomes a critically damped 4th-order trajectory (300 rad/s up to 3°,
slower as 1/√|Δ| beyond); the unit's inverse along it (motor, inertia, damping, the
spring maps with the dead-zone estimates, kinetic friction) is the feed-forward, and
the LQG, designed on the unit's own linearisation 2.5° either side of limp-home
(physical basis [θ, ω, i], one shared observer whose matrices switch with the
trajectory's side), regulates only the deviation from the trajectory, with clamping
anti-windup and feedback of its input-disturbance estimate. Below the dead-zone, once
the trajectory has nearly arrived and static friction holds the plate, knocks position
it (:func:`core.control.trajectory.position_tick`). Its battery results are in
docs/recorded-results.md (``throttlelab battery --controller tuned`` reproduces them).

``tuned-current``: the tuned law with the measured armature current as the observer's
second output, a torque disturbance and a planned stop at limp-home while the current
flips (see :data:`CURRENT_CONFIG`); the campaign's default.
"""

from __future__ import annotations

from collections.abc import Mapping

import numpy as np

from core.control.inverse import InverseModel
from core.control.law import ControlLaw, DeadZone, LawConfig
from core.design.lqg import ControllerWeights, LqgDesign, LqgWeights, ObserverWeights, design_lqg
from core.design.model import DiscreteModel, make_model
from core.design.presets import preset
from core.plant import UnitParams, nominal_unit
from core.plant.linearize import linearize_discrete

CONTROLLERS = ("thesis", "tuned", "tuned-current")
_R2D = 180.0 / np.pi


def thesis_law(dead_zone: DeadZone, **config: object) -> ControlLaw:
    """The thesis' LQG pair with hard compensation and the overlap fix."""
    models, weights = preset("thesis")
    above = design_lqg(models["above"], weights["above"])
    below = design_lqg(models["below"], weights["below"])
    options: dict[str, object] = {"compensation": "hard", "soften_samples": 3, "overlap_fix": True}
    options.update(config)
    cfg = LawConfig(**options)  # type: ignore[arg-type]
    return ControlLaw(above, below, dead_zone, cfg)


# weights per region on the physical states [θ (rad), ω (rad/s), i (A), ∫e (deg·s)] and
# the observer's [θ, ω, i, disturbance (V)] process noise; measurement noise 3e-4 deg²
# (σ ≈ 0.017°). Below the dead-zone the friction is 7 times larger: its velocity weight
# is stronger there. A slower observer or weaker position weights make the battery
# worse: the observer's noise-driven voltage ripple also keeps the plate from sticking
# off target (figures: docs/recorded-results.md).
TUNED_WEIGHTS = {
    "above": {"theta": 4.0, "omega": 2e-4, "integral": 0.01, "disturbance": 1.0, "noise": 3e-4},
    "below": {"theta": 4.0, "omega": 4e-4, "integral": 0.01, "disturbance": 1.0, "noise": 3e-4},
}


#: ``tuned-current``'s state weights: with the measured current pinning the armature's
#: estimate, the loop may brake harder (stronger angle and speed weights)
CURRENT_WEIGHTS = {
    "above": {**TUNED_WEIGHTS["above"], "theta": 16.0, "omega": 3e-3},
    "below": {**TUNED_WEIGHTS["below"], "theta": 16.0, "omega": 6e-3},
}


def _tuned_weights(region: str, table: dict[str, dict[str, float]] | None = None) -> LqgWeights:
    return tuned_weights((table or TUNED_WEIGHTS)[region])


def tuned_weights(w: Mapping[str, float]) -> LqgWeights:
    """LQG weights from one region's row of :data:`TUNED_WEIGHTS` (same keys)."""
    ctrl = ControllerWeights.make(
        Q1=[w["theta"] * _R2D**2, w["omega"] * _R2D**2, 0.0, w["integral"]],
        Q2=1.0,
        Q12=[0.0, 0.0, 0.0, 0.0],
        q=[0.0, 0.0, 0.0, 1.0],
        alpha=0.0,
    )
    obs = ObserverWeights.make(
        R1=[0.0, 0.0, 0.0, w["disturbance"]],
        R2=w["noise"],
        R12=[0.0, 0.0, 0.0, 0.0],
        q=[0.0, 0.0, 0.0, 1.0],
        alpha=0.0,
    )
    return LqgWeights(ctrl, obs)


def tuned_designs(
    unit: UnitParams,
    temperature_c: float | None = None,
    offset_deg: float = 2.5,
    weights: dict[str, dict[str, float]] | None = None,
) -> tuple[LqgDesign, LqgDesign]:
    """LQG designs on the unit's linearisation ``offset_deg`` above and below limp-home."""
    out = []
    for region, off in (("above", offset_deg), ("below", -offset_deg)):
        lin = linearize_discrete(unit, unit.limp_home_deg + off, 1e-3, temperature_c)
        model = make_model(lin.A, lin.B, lin.C, 0.0, 1e-3)
        out.append(design_lqg(model, _tuned_weights(region, weights)))
    return out[0], out[1]


def to_physical_basis(model: DiscreteModel, template: DiscreteModel) -> DiscreteModel:
    """The same third-order model in the state basis of ``template``.

    Both models are brought to their observability basis ``[y, ŷ(k+1), ŷ(k+2)]`` (the
    output and its free predictions, which mean the same for any model), and from there
    into the template's coordinates. With the nominal unit's physical linearisation as
    the template, an identified model (balanced, states without meaning) gets states
    that mean about [θ, ω, i], so the tuned weights and the shared observer apply.
    """
    n = model.A.shape[0]
    if n != template.A.shape[0]:
        raise ValueError(f"model order {n} differs from the template's {template.A.shape[0]}")

    def obsv(A: np.ndarray, C: np.ndarray) -> np.ndarray:
        rows = [C]
        for _ in range(n - 1):
            rows.append(rows[-1] @ A)
        return np.vstack(rows)

    O_m = obsv(model.A, model.C)
    if np.linalg.cond(O_m) > 1e12:
        raise ValueError("model is not observable: no basis change to the template exists")
    T = np.linalg.solve(obsv(template.A, template.C), O_m)
    T_inv = np.linalg.inv(T)
    return make_model(T @ model.A @ T_inv, T @ model.B, model.C @ T_inv, model.D, model.h_s)


def tuned_designs_from_models(
    above: DiscreteModel, below: DiscreteModel, template_unit: UnitParams | None = None
) -> tuple[LqgDesign, LqgDesign]:
    """Tuned LQG designs from given (e.g. identified) third-order models."""
    unit = template_unit or nominal_unit()
    out = []
    for region, model, off in (("above", above, 2.5), ("below", below, -2.5)):
        lin = linearize_discrete(unit, unit.limp_home_deg + off, model.h_s)
        template = make_model(lin.A, lin.B, lin.C, 0.0, model.h_s)
        out.append(design_lqg(to_physical_basis(model, template), _tuned_weights(region)))
    return out[0], out[1]


TUNED_CONFIG = {
    "guard_band_deg": 0.0,
    "trajectory_rad_s": 300.0,
    "trajectory_step_deg": 3.0,
    "trajectory_exponent": 0.5,
    "hold_band_deg": 0.04,
    "hold_window": 32,
    "hold_release_deg": 0.07,
    "hold_below_only": True,
    "knock_band_deg": 0.02,
    "knock_short_band_deg": 0.035,
    "feedforward_band_min_deg": 0.4,
    "anti_windup": "clamping",
    "shared_observer": True,
}

#: ``tuned-current``: the tuned law plus the measured armature current as the observer's
#: second output (σ 10 mA; the CAN status frame carries it in 2 mA steps), the observer
#: fed against the unclipped feed-forward, and the angle-only gains for a plate static
#: friction holds more than 0.03° off target below the dead-zone. Three things make it
#: the one to run on a spread of units with estimated edges:
#:
#: * ``torque_disturbance``: the observer's disturbance is a torque on the plate (in
#:   volts at stall), slow (process noise 1e-2 against the angle-only law's 1), and the
#:   loop holds the standing current that cancels it. A voltage disturbance is pinned by
#:   the measured current, so an edge error goes unseen and fails the steps on that
#:   side.
#: * ``crossing_stop``: the plan stops at the overlap band while the armature flips its
#:   current by both preloads (the plate sits at limp-home meanwhile), then goes on from
#:   rest at the far edge; the feed-forward uses the unit's own overlap band. For a
#:   target within 0.2 deg beyond the band the current flips along a ramp: inside the
#:   band the plate follows the current, and a flip at full voltage threw it past.
#: * firmer weights (:data:`CURRENT_WEIGHTS`).
#:
#: Positioning below the dead-zone holds the armature current at the holding value, not
#: only the voltage (the kernel does that whenever the current is measured).
#:
#: Its battery and campaign results against ``tuned``: docs/recorded-results.md.
CURRENT_CONFIG = {
    "current_noise_a": 0.01,
    "observe_raw_feedforward": True,
    "dither_band_deg": 0.03,
    "torque_disturbance": True,
    "current_disturbance_noise": 0.01,
    "crossing_stop": True,
    "feedforward_band_min_deg": 0.0,
    "track_resistance": True,
}


def tuned_law_from_models(
    above: DiscreteModel,
    below: DiscreteModel,
    dead_zone: DeadZone,
    voltage_limit_v: float = 12.0,
    friction_v: tuple[float, float] | None = None,
    template_unit: UnitParams | None = None,
    rise_v: tuple[tuple[tuple[float, ...], tuple[float, ...]], ...] | None = None,
) -> ControlLaw:
    """The tuned controller designed from given models (see :func:`to_physical_basis`).

    The feed-forward's inverse model is fitted to the models themselves (inertia, motor
    constant, per-side stiffness and damping; the armature's R and L from the template
    unit, see :meth:`InverseModel.fit_to_models`); the kinetic friction
    ``(above, below)`` [V] from ``friction_v`` (e.g. an identification's
    friction test) or else the template unit's; the springs' rise beyond the edges
    ``(above, below)``, each ``(offsets [deg], volts)``, from ``rise_v`` (e.g. the static
    map of the identification's dead-zone sweep) or else linear with the models'
    stiffness.
    """
    unit = template_unit or nominal_unit()
    a, b = tuned_designs_from_models(above, below, unit)
    if friction_v is None:
        friction_v = (
            unit.volts(unit.kinetic_friction_above_nm),
            unit.volts(unit.kinetic_friction_below_nm),
        )
    inverse = InverseModel.fit_to_models(
        (a.model.A, a.model.B, a.model.C),
        (b.model.A, b.model.B, b.model.C),
        a.model.h_s,
        unit.resistance_ohm,
        unit.inductance_h,
        InverseModel.from_unit(unit),
        friction_v[0],
        friction_v[1],
        rise_v[0] if rise_v else None,
        rise_v[1] if rise_v else None,
    )
    cfg = LawConfig(voltage_limit_v=voltage_limit_v, **TUNED_CONFIG)  # type: ignore[arg-type]
    return ControlLaw(a, b, dead_zone, cfg, inverse=inverse)


def make_law(
    name: str, unit: UnitParams, dead_zone: DeadZone, *, temperature_c: float | None = None
) -> ControlLaw:
    """A named controller for ``unit`` using the given dead-zone estimates."""
    if name == "thesis":
        return thesis_law(dead_zone, voltage_limit_v=unit.voltage_limit_v)
    if name == "tuned":
        above, below = tuned_designs(unit, temperature_c)
        cfg = LawConfig(voltage_limit_v=unit.voltage_limit_v, **TUNED_CONFIG)  # type: ignore[arg-type]
        inverse = InverseModel.from_unit(unit, temperature_c)
        return ControlLaw(above, below, dead_zone, cfg, inverse=inverse)
    if name == "tuned-current":
        above, below = tuned_designs(unit, temperature_c, weights=CURRENT_WEIGHTS)
        options = {**TUNED_CONFIG, **CURRENT_CONFIG}
        cfg = LawConfig(voltage_limit_v=unit.voltage_limit_v, **options)  # type: ignore[arg-type]
        inverse = InverseModel.from_unit(unit, temperature_c)
        return ControlLaw(above, below, dead_zone, cfg, inverse=inverse)
    raise ValueError(f"unknown controller {name!r}; known: {', '.join(CONTROLLERS)}")
