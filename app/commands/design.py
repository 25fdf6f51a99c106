"""``throttlelab design``: LQG designs above and below the dead-zone."""

from __future__ import annotations

import argparse
import json
from pathlib import Path
from typing import Any

from core.design import DesignError, LqgWeights, design_lqg, preset
from core.design.presets import PRESETS, THESIS_WEIGHTS
from core.design.serialize import design_summary, model_from_dict, weights_from_dict

REGIONS = ("above", "below")


def register(subparsers: Any) -> None:
    """Add the ``design`` sub-command."""
    p = subparsers.add_parser(
        "design",
        help="design the LQG controllers (gains, observer, margins)",
        description=(
            "Design the LQG controllers with integral action and a disturbance Kalman "
            "predictor. Poles are printed as [re, im] pairs (z-plane); K is the predictor gain."
        ),
    )
    src = p.add_mutually_exclusive_group()
    src.add_argument("--preset", help=f"a named preset ({', '.join(PRESETS)}); default thesis")
    src.add_argument(
        "--from-identification",
        metavar="FILE",
        help='JSON {"above": {"model": {"A","B","C","D"}}, "below": {...}, "h": 0.001}',
    )
    p.add_argument(
        "--weights",
        metavar="FILE",
        help='JSON weights {"controller": {...}, "observer": {...}}, optionally per region',
    )
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(func=run)


def _load_json(path_text: str, option: str) -> Any:
    path = Path(path_text)
    if not path.is_file():
        raise ValueError(f"{option}: no such file {path_text!r}")
    try:
        return json.loads(path.read_text(encoding="utf-8"))
    except (json.JSONDecodeError, UnicodeDecodeError) as exc:
        raise ValueError(f"{option}: {path_text!r} is not valid JSON ({exc})") from exc


def _weights_file(path_text: str) -> dict[str, LqgWeights]:
    data = _load_json(path_text, "--weights")
    try:
        if isinstance(data, dict) and any(r in data for r in REGIONS):
            return {r: weights_from_dict(data[r], f"--weights {r}") for r in REGIONS if r in data}
        w = weights_from_dict(data, "--weights")
    except DesignError as exc:
        raise ValueError(f"--weights: {exc}") from exc
    return {r: w for r in REGIONS}


def _identification_models(path_text: str) -> dict[str, Any]:
    data = _load_json(path_text, "--from-identification")
    if not isinstance(data, dict):
        raise ValueError("--from-identification: the file must hold a JSON object")
    h = data.get("h", 0.001)
    if not isinstance(h, int | float) or isinstance(h, bool) or not h > 0:
        raise ValueError(f"--from-identification: h must be a positive number, got {h!r}")
    regions = [r for r in REGIONS if r in data]
    if not regions:
        raise ValueError('--from-identification: the file has neither "above" nor "below"')
    models = {}
    for r in regions:
        entry = data[r]
        if not isinstance(entry, dict) or "model" not in entry:
            raise ValueError(f'--from-identification: "{r}" has no "model"')
        try:
            models[r] = model_from_dict(entry["model"], float(h), f"{r}.model")
        except DesignError as exc:
            raise ValueError(f"--from-identification: {exc}") from exc
    return models


def _fmt(x: float | None, spec: str = ".2f") -> str:
    return "—" if x is None else format(x, spec)


def _pairs(poles: list[list[float]]) -> str:
    return ", ".join(f"{re:.4f}{im:+.4f}j" if im else f"{re:.4f}" for re, im in poles)


def run(args: argparse.Namespace) -> int:
    """Design and print."""
    if args.from_identification:
        models = _identification_models(args.from_identification)
        weights: dict[str, LqgWeights] = dict(THESIS_WEIGHTS)
    else:
        models, weights = preset(args.preset or "thesis")
    if args.weights:
        weights.update(_weights_file(args.weights))
    out: dict[str, Any] = {}
    for region, model in models.items():
        if region not in weights:
            raise ValueError(f"--weights: no weights for region {region!r}")
        try:
            out[region] = design_summary(design_lqg(model, weights[region]))
        except DesignError as exc:
            raise ValueError(f"{region}: {exc}") from exc
    if args.json:
        print(json.dumps(out, indent=2))
        return 0
    for region, s in out.items():
        print(f"[{region}]")
        print("  L (u = -L [x; x_i])   " + "  ".join(f"{v: .6g}" for v in s["L"]))
        print("  K (predictor)         " + "  ".join(f"{v: .6g}" for v in s["K"]))
        print("  closed-loop poles     " + _pairs(s["closed_loop_poles"]))
        print("  observer poles        " + _pairs(s["observer_poles"]))
        print(
            f"  gain margin           {_fmt(s['gain_margin_db'])} dB"
            f" at {_fmt(s['gain_margin_rad_s'], '.1f')} rad/s"
        )
        print(
            f"  phase margin          {_fmt(s['phase_margin_deg'])} deg"
            f" at {_fmt(s['crossover_rad_s'], '.1f')} rad/s"
        )
        print(f"  bandwidth (T, -3 dB)  {_fmt(s['bandwidth_rad_s'], '.1f')} rad/s")
        print(f"  bandwidth (y/r)       {_fmt(s['reference_bandwidth_rad_s'], '.1f')} rad/s")
        print(
            f"  peak |S|, |T|         {_fmt(s['peak_sensitivity_db'])} dB,"
            f" {_fmt(s['peak_complementary_db'])} dB"
        )
    return 0
