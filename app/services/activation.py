"""Activate an approved parameter set on a connected unit, and build laws from set content.

:func:`law_from_content` turns a set's ``dead_zone`` and ``controller`` sections (with
``plant_models`` when the controller was designed on identified models) into a
``core.control`` law: either a named controller (``controller.preset``: ``thesis`` or
``tuned``) or the LQG pair re-designed from the stored models and weights, checked
against the stored gains so that what runs is what was approved. The battery job uses
the same function, so a battery scores exactly the law an activation installs.

:func:`content_law` is the runtime worker's factory (a ``LawSpec`` target);
:func:`activate` sends it with ``set_law`` to the unit's worker — only for an approved
set, only on a connected unit whose loop is not running the law — and audits it.
"""

from __future__ import annotations

import concurrent.futures
from typing import Any

import numpy as np
from pydantic import BaseModel

from app.store import Actor, Conflict, ValidationError, audit, paramsets
from app.store.permissions import require

LAW_FACTORY = "app.services.activation:content_law"
REGIONS = ("above", "below")
_SECTIONS = ("dead_zone", "controller", "plant_models")


class ActivationOut(BaseModel):
    set_id: int
    unit_id: int
    version: int
    content_hash: str
    law: str
    controller: str


def _section(content: dict[str, Any], name: str) -> dict[str, Any]:
    value = content.get(name)
    if not isinstance(value, dict):
        raise ValidationError(f"content.{name}", "is required to build a control law")
    return value


def _number(section: dict[str, Any], key: str, path: str) -> float:
    value = section.get(key)
    if not isinstance(value, int | float) or isinstance(value, bool):
        raise ValidationError(f"{path}.{key}", f"must be a number, got {value!r}")
    return float(value)


def controller_name(content: dict[str, Any]) -> str:
    """``preset:<name>`` or ``designed`` for the set's controller section."""
    controller = _section(content, "controller")
    preset = controller.get("preset")
    return f"preset:{preset}" if preset else "designed"


def law_from_content(
    content: dict[str, Any], address: str = "nominal", temperature_c: float | None = None
) -> Any:
    """The control law a parameter set's content describes (ValidationError naming the field).

    ``address`` names the simulated unit whose voltage limit and (for a preset) whose
    linearisation the law uses.
    """
    from core.control.factory import CONTROLLERS, make_law
    from core.control.law import ControlLaw, DeadZone, LawConfig
    from core.design import DesignError, design_lqg
    from core.design.serialize import model_from_dict, weights_from_dict
    from core.plant import resolve_unit

    unit = resolve_unit(address)
    dz = _section(content, "dead_zone")
    dead_zone = DeadZone(
        b_u_v=_number(dz, "b_u_v", "content.dead_zone"),
        b_l_v=_number(dz, "b_l_v", "content.dead_zone"),
        dzpos_deg=_number(dz, "limp_home_deg", "content.dead_zone"),
    )
    controller = _section(content, "controller")
    preset = controller.get("preset")
    if preset is not None:
        if preset not in CONTROLLERS:
            raise ValidationError("content.controller.preset", f"must be one of {CONTROLLERS}")
        return make_law(str(preset), unit, dead_zone, temperature_c=temperature_c)
    models = _section(content, "plant_models")
    designs = []
    for region in REGIONS:
        path = f"content.controller.{region}"
        entry = controller.get(region)
        if not isinstance(entry, dict) or not isinstance(entry.get("weights"), dict):
            raise ValidationError(f"{path}.weights", "is required (or give controller.preset)")
        model = models.get(region)
        if not isinstance(model, dict):
            raise ValidationError(f"content.plant_models.{region}", "is required")
        try:
            plant = model_from_dict(
                {
                    "A": model.get("A"),
                    "B": np.ravel(np.asarray(model.get("B"), dtype=float)).tolist(),
                    "C": np.ravel(np.asarray(model.get("C"), dtype=float)).tolist(),
                    "D": float(np.ravel(np.asarray(model.get("D", 0.0), dtype=float))[0]),
                },
                _number(model, "period_s", f"content.plant_models.{region}"),
                f"content.plant_models.{region}",
            )
            design = design_lqg(plant, weights_from_dict(entry["weights"], f"{path}.weights"))
        except (DesignError, TypeError, ValueError) as exc:
            if isinstance(exc, ValidationError):
                raise
            raise ValidationError(path, f"cannot design: {exc}") from None
        stored = entry.get("state_feedback_gain")
        if stored is not None and not np.allclose(
            np.ravel(design.L), np.ravel(np.asarray(stored, dtype=float)), rtol=1e-6, atol=1e-9
        ):
            raise ValidationError(
                f"{path}.state_feedback_gain", "does not match the design of the stored weights"
            )
        designs.append(design)
    comp = controller.get("compensation") or {}
    fix = controller.get("overlap_fix") or {}
    try:
        config = LawConfig(
            compensation=str(comp.get("mode", "hard")),
            soften_samples=int(comp.get("soften_samples", 3)),
            overlap_fix=bool(fix.get("enabled", False)),
            fix_band_deg=float(fix.get("band_deg", 2.0)),
            voltage_limit_v=float(controller.get("saturation_v", unit.voltage_limit_v)),
            guard_band_deg=float(dz.get("guard_band_deg", 0.5)),
        )
    except (TypeError, ValueError) as exc:
        raise ValidationError("content.controller", f"bad law configuration: {exc}") from None
    return ControlLaw(designs[0], designs[1], dead_zone, config)


def content_law(
    content: dict[str, Any], address: str = "nominal", temperature_c: float | None = None
) -> Any:
    """Runtime worker factory: :func:`law_from_content`, warmed up (compiled) at once."""
    law = law_from_content(content, address, temperature_c)
    start = float(content["dead_zone"]["limp_home_deg"])
    law.reset(start)
    law.update(start, start + 5.0)
    law.reset(start)
    return law


def law_content(content: dict[str, Any]) -> dict[str, Any]:
    """The sections a law is built from (what crosses to the worker)."""
    return {k: content[k] for k in _SECTIONS if k in content}


def activate(ctx: Any, actor: Actor, set_id: int) -> ActivationOut:
    """Install an approved set's law on its connected unit (engineer or higher); audited."""
    from app.runtime import RuntimeCommandError, WorkerDiedError
    from app.services.runtime import COMMAND_TIMEOUT_S, NotConnected, RuntimeUnavailable

    require(actor, "parameter_set.review")
    with ctx.store.session() as session:
        ps = paramsets.get_set(session, set_id)
        unit = ps.unit
        if ps.status != "approved":
            raise Conflict(
                f"parameter set {ps.id} is {ps.status}; only the approved set is activated"
            )
        content = dict(ps.content)
        unit_id, version, chash = ps.unit_id, ps.version, ps.content_hash
        settings = dict(unit.connection_settings)
    if unit_id not in ctx.live.connected_ids():
        raise NotConnected(
            f"unit {unit_id} is not connected; POST /api/units/{unit_id}/connect first"
        )
    kwargs: dict[str, Any] = {
        "content": law_content(content),
        "address": str(settings.get("address", "nominal")),
    }
    if "temperature_c" in settings:
        kwargs["temperature_c"] = settings["temperature_c"]
    law_from_content(kwargs["content"], kwargs["address"], kwargs.get("temperature_c"))
    runtime = ctx.live._get(unit_id)
    try:
        runtime.request(
            "set_law", timeout_s=COMMAND_TIMEOUT_S * 3, factory=LAW_FACTORY, kwargs=kwargs
        )
    except RuntimeCommandError as exc:
        raise Conflict(f"unit {unit_id}: {exc}") from None
    except WorkerDiedError as exc:
        raise Conflict(f"unit {unit_id}: {exc}; connect again to restart it") from None
    except concurrent.futures.TimeoutError:
        raise RuntimeUnavailable(f"unit {unit_id}: worker did not answer set_law") from None
    name = controller_name(content)
    with ctx.store.transaction() as session:
        audit.record(
            session,
            actor,
            "parameter_set.activate",
            unit_id=unit_id,
            parameter_set_id=set_id,
            version=version,
            new_content_hash=chash,
            details={"law": LAW_FACTORY, "controller": name},
        )
    return ActivationOut(
        set_id=set_id,
        unit_id=unit_id,
        version=version,
        content_hash=chash,
        law=LAW_FACTORY,
        controller=name,
    )
