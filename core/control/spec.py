"""A control law built from a parameter set's content alone (SPEC §7).

The content names the controller (``controller.preset``: ``thesis``, ``tuned`` or
``tuned-current``) and carries everything that law needs of the unit: the dead-zone
estimates and the overlap band (``dead_zone``), and for the trajectory laws the physical
model the feed-forward inverts and the LQG is designed on (``physical_model``: inertia,
motor constant, R and L as measured, per-side damping, the static map beyond each edge
in motor volts, kinetic friction per side, whether the current is measured). No unit
address and no simulator record enter: the same content builds the same law on any
station.

The tuned laws' LQG designs linearise that physical model 2.5° either side of the
dead-zone: states ``[θ − θ* (rad), ω (rad/s), i − i* (A)]``, the stiffness the slope of
the static map there.
"""

from __future__ import annotations

import itertools
import math
from collections.abc import Mapping
from dataclasses import replace
from typing import Any

import numpy as np
import scipy.linalg

from core.control.inverse import InverseModel
from core.control.law import ControlLaw, DeadZone, Gains, LawConfig
from core.design.lqg import LqgDesign, design_lqg, lqg_gains
from core.design.model import DiscreteModel, make_model

DEG = math.pi / 180.0
PRESETS = ("thesis", "tuned", "tuned-current")
#: the LQG designs linearise the physical model this far either side of the dead-zone
LINEARISATION_OFFSET_DEG = 2.5
#: the motor command's saturation when a set names none (SPEC §1) [V]
DEFAULT_SATURATION_V = 12.0
#: the armature resistance ratios (to the commissioned R) a tracking law has designs
#: for: copper from −40 to 120 °C is 0.77…1.39 of its value at 20 °C, and a set may be
#: commissioned anywhere in that range
SCHEDULE_RATIO_RANGE = (0.6, 1.8)
#: neighbouring scheduled designs differ by this factor in R
SCHEDULE_RATIO_STEP = 1.08
#: a central difference of this width [deg] gives the static map's local slope
SLOPE_DELTA_DEG = 1e-3


class LawContentError(ValueError):
    """Content that builds no law; ``field`` names the offending entry."""

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message


def _section(content: Mapping[str, Any], name: str) -> Mapping[str, Any]:
    value = content.get(name)
    if not isinstance(value, Mapping):
        raise LawContentError(f"content.{name}", "is required to build a control law")
    return value


def _number(section: Mapping[str, Any], key: str, path: str) -> float:
    value = section.get(key)
    if isinstance(value, bool) or not isinstance(value, int | float) or not math.isfinite(value):
        raise LawContentError(f"{path}.{key}", f"must be a finite number, got {value!r}")
    return float(value)


def _table(section: Mapping[str, Any], key: str, path: str) -> tuple[float, ...]:
    value = section.get(key)
    try:
        arr = np.asarray(value, dtype=float)
    except (TypeError, ValueError):
        arr = np.zeros(0)
    if arr.ndim != 1 or arr.size < 2 or not np.all(np.isfinite(arr)):
        raise LawContentError(f"{path}.{key}", "must be a list of at least two finite numbers")
    return tuple(float(x) for x in arr)


# ---------------------------------------------------------------- physical model


def physical_model_to_content(inverse: InverseModel, current_noise_a: float) -> dict[str, Any]:
    """The ``physical_model`` section for an inverse model."""
    return {
        "inertia_kgm2": inverse.inertia_kgm2,
        "torque_constant_nm_per_a": inverse.torque_constant_nm_per_a,
        "resistance_ohm": inverse.resistance_ohm,
        "inductance_h": inverse.inductance_h,
        "damping_above_nms": inverse.damping_above_nms,
        "damping_below_nms": inverse.damping_below_nms,
        "friction_above_v": inverse.friction_above_v,
        "friction_below_v": inverse.friction_below_v,
        "static_map_above_offsets_deg": list(inverse.rise_above_deg),
        "static_map_above_rise_v": list(inverse.rise_above_v),
        "static_map_below_offsets_deg": list(inverse.rise_below_deg),
        "static_map_below_rise_v": list(inverse.rise_below_v),
        "current_measured": current_noise_a > 0,
        "current_noise_a": current_noise_a,
    }


def physical_model_from_content(content: Mapping[str, Any]) -> InverseModel:
    """The inverse model of ``physical_model`` (overlap band from ``dead_zone``)."""
    path = "content.physical_model"
    pm = _section(content, "physical_model")
    dz = _section(content, "dead_zone")
    values = {
        key: _number(pm, key, path)
        for key in (
            "inertia_kgm2",
            "torque_constant_nm_per_a",
            "resistance_ohm",
            "inductance_h",
            "damping_above_nms",
            "damping_below_nms",
            "friction_above_v",
            "friction_below_v",
        )
    }
    for key in ("inertia_kgm2", "torque_constant_nm_per_a", "resistance_ohm", "inductance_h"):
        if not values[key] > 0:
            raise LawContentError(f"{path}.{key}", f"must be > 0, got {values[key]}")
    tables = {}
    for side in ("above", "below"):
        offs = _table(pm, f"static_map_{side}_offsets_deg", path)
        rise = _table(pm, f"static_map_{side}_rise_v", path)
        if len(offs) != len(rise):
            raise LawContentError(
                f"{path}.static_map_{side}_rise_v", "must have one entry per offset"
            )
        if offs[0] != 0.0 or any(b <= a for a, b in itertools.pairwise(offs)):
            raise LawContentError(
                f"{path}.static_map_{side}_offsets_deg", "must start at 0 and increase"
            )
        tables[side] = (offs, rise)
    band = _number(dz, "overlap_band_deg", "content.dead_zone")
    return InverseModel(
        **values,
        overlap_half_deg=max(band, 0.05),
        rise_above_deg=tables["above"][0],
        rise_above_v=tables["above"][1],
        rise_below_deg=tables["below"][0],
        rise_below_v=tables["below"][1],
    )


def stiffness_nm_per_rad(inverse: InverseModel, side: str, offset_deg: float) -> float:
    """The spring's local stiffness ``offset_deg`` from limp-home on ``side``."""
    offs, rise = (
        (inverse.rise_above_deg, inverse.rise_above_v)
        if side == "above"
        else (inverse.rise_below_deg, inverse.rise_below_v)
    )
    d = SLOPE_DELTA_DEG
    slope_v_per_deg = (
        np.interp(offset_deg + d, offs, rise) - np.interp(offset_deg - d, offs, rise)
    ) / (2 * d)
    return float(slope_v_per_deg / DEG * inverse.torque_constant_nm_per_a / inverse.resistance_ohm)


def linearize(inverse: InverseModel, side: str, offset_deg: float, h_s: float) -> DiscreteModel:
    """ZOH model from voltage to angle [deg] ``offset_deg`` from limp-home on ``side``."""
    j, km = inverse.inertia_kgm2, inverse.torque_constant_nm_per_a
    r, ind = inverse.resistance_ohm, inverse.inductance_h
    damping = inverse.damping_above_nms if side == "above" else inverse.damping_below_nms
    k = stiffness_nm_per_rad(inverse, side, offset_deg)
    a = np.array([[0.0, 1.0, 0.0], [-k / j, -damping / j, km / j], [0.0, -km / ind, -r / ind]])
    b = np.array([[0.0], [0.0], [1.0 / ind]])
    big = np.zeros((4, 4))
    big[:3, :3] = a * h_s
    big[:3, 3:] = b * h_s
    e = scipy.linalg.expm(big)
    return make_model(e[:3, :3], e[:3, 3:], np.array([[1.0 / DEG, 0.0, 0.0]]), 0.0, h_s)


def tuned_designs(
    inverse: InverseModel,
    weights: Mapping[str, Mapping[str, float]],
    offset_deg: float = LINEARISATION_OFFSET_DEG,
    h_s: float = 1e-3,
) -> tuple[LqgDesign, LqgDesign]:
    """The tuned LQG designs above and below on the physical model's linearisation."""
    from core.control.factory import tuned_weights

    out = [
        design_lqg(linearize(inverse, side, offset_deg, h_s), tuned_weights(weights[side]))
        for side in ("above", "below")
    ]
    return out[0], out[1]


def schedule_ratios(
    lowest: float = SCHEDULE_RATIO_RANGE[0],
    highest: float = SCHEDULE_RATIO_RANGE[1],
    step: float = SCHEDULE_RATIO_STEP,
) -> tuple[float, ...]:
    """Resistance ratios a geometric ``step`` apart from ``lowest`` to ``highest``, 1.0
    among them (the commissioned design)."""
    down = math.floor(math.log(lowest) / math.log(step))
    up = math.ceil(math.log(highest) / math.log(step))
    return tuple(step**k for k in range(down, up + 1))


def resistance_schedule(
    inverse: InverseModel,
    weights: Mapping[str, Mapping[str, float]],
    offset_deg: float = LINEARISATION_OFFSET_DEG,
    ratios: tuple[float, ...] | None = None,
    own: tuple[LqgDesign, LqgDesign] | None = None,
) -> tuple[tuple[float, Gains, Gains], ...]:
    """The tuned designs re-done on the physical model at each armature resistance
    ratio (what temperature changes), for a law that tracks the resistance; at ratio 1
    the law's ``own`` designs when given."""
    from core.control.factory import tuned_weights

    out: list[tuple[float, Gains, Gains]] = []
    for ratio in ratios or schedule_ratios():
        if ratio == 1.0 and own is not None:
            out.append((ratio, *own))
            continue
        at_ratio = inverse.at_resistance_ratio(ratio)
        above, below = (
            lqg_gains(linearize(at_ratio, side, offset_deg, 1e-3), tuned_weights(weights[side]))
            for side in ("above", "below")
        )
        out.append((ratio, above, below))
    return tuple(out)


# ---------------------------------------------------------------- the law


def dead_zone_from_content(content: Mapping[str, Any]) -> DeadZone:
    dz = _section(content, "dead_zone")
    path = "content.dead_zone"
    dead_zone = DeadZone(
        b_u_v=_number(dz, "b_u_v", path),
        b_l_v=_number(dz, "b_l_v", path),
        dzpos_deg=_number(dz, "limp_home_deg", path),
    )
    if dead_zone.b_u_v < 0 or dead_zone.b_l_v > 0:
        raise LawContentError(path, "needs b_u_v >= 0 and b_l_v <= 0")
    return dead_zone


def _settings(controller: Mapping[str, Any], defaults: Mapping[str, Any]) -> LawConfig:
    """LawConfig from the preset's defaults and the content's ``controller.settings``."""
    stored = controller.get("settings") or {}
    if not isinstance(stored, Mapping):
        raise LawContentError("content.controller.settings", "must be an object")
    known = set(LawConfig.__dataclass_fields__)
    for key in stored:
        if key not in known:
            raise LawContentError(f"content.controller.settings.{key}", "is no law setting")
    options = {**defaults, **stored}
    options["voltage_limit_v"] = float(controller.get("saturation_v", DEFAULT_SATURATION_V))
    try:
        return LawConfig(**options)
    except (TypeError, ValueError) as exc:
        raise LawContentError("content.controller.settings", str(exc)) from None


def _check_gains(controller: Mapping[str, Any], designs: tuple[LqgDesign, LqgDesign]) -> None:
    """The stored gains, when present, must be what the stored model and weights design."""
    gains = controller.get("gains") or {}
    for side, design in zip(("above", "below"), designs, strict=True):
        stored = (gains.get(side) or {}).get("state_feedback_gain")
        if stored is None:
            continue
        if not np.allclose(np.ravel(design.L), np.ravel(np.asarray(stored, dtype=float)),
                           rtol=1e-6, atol=1e-9):  # fmt: skip
            raise LawContentError(
                f"content.controller.gains.{side}.state_feedback_gain",
                "does not match the design of the stored physical model and weights",
            )


def preset_defaults(preset: str) -> tuple[dict[str, Any], dict[str, dict[str, float]]]:
    """(law settings, design weights) a preset starts from."""
    from core.control.factory import CURRENT_CONFIG, CURRENT_WEIGHTS, TUNED_CONFIG, TUNED_WEIGHTS

    if preset == "tuned":
        return dict(TUNED_CONFIG), {k: dict(v) for k, v in TUNED_WEIGHTS.items()}
    if preset == "tuned-current":
        settings = {**TUNED_CONFIG, **CURRENT_CONFIG}
        return settings, {k: dict(v) for k, v in CURRENT_WEIGHTS.items()}
    return {}, {}


def _model(entry: Any, path: str) -> DiscreteModel:
    from core.design import DesignError
    from core.design.serialize import model_from_dict

    if not isinstance(entry, Mapping):
        raise LawContentError(path, "is required")
    try:
        return model_from_dict(
            {
                "A": entry.get("A"),
                "B": np.ravel(np.asarray(entry.get("B"), dtype=float)).tolist(),
                "C": np.ravel(np.asarray(entry.get("C"), dtype=float)).tolist(),
                "D": float(np.ravel(np.asarray(entry.get("D", 0.0), dtype=float))[0]),
            },
            _number(entry, "period_s", path),
            path,
        )
    except (DesignError, TypeError, ValueError) as exc:
        if isinstance(exc, LawContentError):
            raise
        raise LawContentError(path, f"is no state-space model: {exc}") from None


def designed_law(content: Mapping[str, Any]) -> ControlLaw:
    """The LQG pair re-designed from ``plant_models`` and the stored weights (no preset),
    checked against the stored gains so that what runs is what was approved."""
    from core.design import DesignError
    from core.design.serialize import weights_from_dict

    dead_zone = dead_zone_from_content(content)
    controller = _section(content, "controller")
    models = _section(content, "plant_models")
    designs = []
    for region in ("above", "below"):
        path = f"content.controller.{region}"
        entry = controller.get(region)
        if not isinstance(entry, Mapping) or not isinstance(entry.get("weights"), Mapping):
            raise LawContentError(f"{path}.weights", "is required (or give controller.preset)")
        plant = _model(models.get(region), f"content.plant_models.{region}")
        try:
            design = design_lqg(plant, weights_from_dict(entry["weights"], f"{path}.weights"))
        except (DesignError, TypeError, ValueError) as exc:
            raise LawContentError(path, f"cannot design: {exc}") from None
        stored = entry.get("state_feedback_gain")
        if stored is not None and not np.allclose(
            np.ravel(design.L), np.ravel(np.asarray(stored, dtype=float)), rtol=1e-6, atol=1e-9
        ):
            raise LawContentError(
                f"{path}.state_feedback_gain", "does not match the design of the stored weights"
            )
        designs.append(design)
    comp = controller.get("compensation") or {}
    fix = controller.get("overlap_fix") or {}
    dz = _section(content, "dead_zone")
    saturation = controller.get("saturation_v", DEFAULT_SATURATION_V)
    try:
        config = LawConfig(
            compensation=str(comp.get("mode", "hard")),
            soften_samples=int(comp.get("soften_samples", 3)),
            overlap_fix=bool(fix.get("enabled", False)),
            fix_band_deg=float(fix.get("band_deg", 2.0)),
            voltage_limit_v=float(saturation),
            guard_band_deg=float(dz.get("guard_band_deg", 0.5)),
        )
    except (TypeError, ValueError) as exc:
        raise LawContentError("content.controller", f"bad law configuration: {exc}") from None
    return ControlLaw(designs[0], designs[1], dead_zone, config)


def law_from_content(content: Mapping[str, Any]) -> ControlLaw:
    """The control law ``content`` describes (:class:`LawContentError` naming the field):
    a preset built from the set's own measurements, or (no preset) the LQG pair designed
    on the stored plant models and weights."""
    from core.control.factory import thesis_law

    if not isinstance(content, Mapping):
        raise LawContentError("content", "must be an object")
    controller = _section(content, "controller")
    preset = controller.get("preset")
    if preset is None:
        return designed_law(content)
    if preset not in PRESETS:
        raise LawContentError("content.controller.preset", f"must be one of {PRESETS}")
    dead_zone = dead_zone_from_content(content)
    saturation = (
        _number(controller, "saturation_v", "content.controller")
        if "saturation_v" in controller
        else DEFAULT_SATURATION_V
    )
    if preset == "thesis":
        return thesis_law(dead_zone, voltage_limit_v=saturation)
    defaults, weights = preset_defaults(str(preset))
    design = controller.get("design") or {}
    stored = design.get("weights") if isinstance(design, Mapping) else None
    if stored is not None:
        weights = {side: {**weights[side], **stored.get(side, {})} for side in weights}
    inverse = physical_model_from_content(content)
    linearised_at = float(design.get("linearisation_offset_deg", LINEARISATION_OFFSET_DEG))
    try:
        designs = tuned_designs(inverse, weights, linearised_at)
    except (ValueError, np.linalg.LinAlgError) as exc:
        raise LawContentError("content.physical_model", f"cannot design: {exc}") from None
    _check_gains(controller, designs)
    config = _settings(controller, defaults)
    pm = _section(content, "physical_model")
    noise = 0.0
    if preset == "tuned-current":
        if not pm.get("current_measured", False):
            raise LawContentError(
                "content.physical_model.current_measured",
                "tuned-current needs the unit's measured current (use tuned)",
            )
        noise = _number(pm, "current_noise_a", "content.physical_model")
    offset = float(pm.get("current_offset_a", 0.0)) if preset == "tuned-current" else 0.0
    config = replace(config, current_noise_a=noise, current_offset_a=offset)
    guard = _section(content, "dead_zone").get("guard_band_deg")
    if isinstance(guard, int | float) and not isinstance(guard, bool) and guard > 0:
        config = replace(config, guard_band_deg=float(guard))
    schedule = (
        resistance_schedule(inverse, weights, linearised_at, own=designs)
        if config.track_resistance or config.track_resistance_from_edges
        else ()
    )
    try:
        return ControlLaw(
            designs[0], designs[1], dead_zone, config, inverse=inverse, resistance_schedule=schedule
        )
    except ValueError as exc:
        raise LawContentError("content.controller", str(exc)) from exc
