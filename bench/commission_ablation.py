"""Which measured quantity costs the battery? A labelled comparison with the truth.

Commissions simulated units from scratch (the set knows the unit only through what was
measured), then runs the verification battery on the set as commissioned and on copies
in which ONE group of the measured content is replaced by the simulator's truth at the
unit's temperature. A group whose truth recovers steps is where commissioning measures
(or the law uses the measurement) badly. The truth enters only these labelled copies.

.venv/bin/python bench/commission_ablation.py [--seed S] [--units N]
    [--temperatures -40,20,120] [--noise-seed K] [--groups a,b,...]
"""

from __future__ import annotations

import argparse
import copy
import sys
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.threads import limit_blas_threads

limit_blas_threads()

from app.campaign.pair import truth_dead_zone  # noqa: E402
from app.experiments import commission  # noqa: E402
from app.experiments.battery import run_battery  # noqa: E402
from bench.seeds import is_development_seed  # noqa: E402
from core.control.inverse import InverseModel  # noqa: E402
from core.control.spec import law_from_content, physical_model_to_content  # noqa: E402
from core.plant.params import UnitParams, draw_unit  # noqa: E402
from hardware.simulated import SimulatedThrottle  # noqa: E402

Content = dict[str, Any]

#: groups of the physical model, by the content keys they hold
PHYSICS_GROUPS: dict[str, tuple[str, ...]] = {
    "inertia": ("inertia_kgm2",),
    "motor": ("torque_constant_nm_per_a",),
    "resistance": ("resistance_ohm",),
    "inductance": ("inductance_h",),
    "damping": ("damping_above_nms", "damping_below_nms"),
    "friction": ("friction_above_v", "friction_below_v"),
    "static_map": (
        "static_map_above_offsets_deg",
        "static_map_above_rise_v",
        "static_map_below_offsets_deg",
        "static_map_below_rise_v",
    ),
}


def truth_physics(unit: UnitParams, temperature_c: float, noise_a: float) -> dict[str, Any]:
    return physical_model_to_content(InverseModel.from_unit(unit, temperature_c), noise_a)


def _with_physics(keys: tuple[str, ...]) -> Callable[[Content, UnitParams, float], Content]:
    def swap(content: Content, unit: UnitParams, temperature_c: float) -> Content:
        out = copy.deepcopy(content)
        pm = out["physical_model"]
        truth = truth_physics(unit, temperature_c, pm["current_noise_a"])
        pm.update({k: truth[k] for k in keys})
        return out

    return swap


def _edges(content: Content, unit: UnitParams, temperature_c: float) -> Content:
    out = copy.deepcopy(content)
    dz = truth_dead_zone(unit, temperature_c)
    out["dead_zone"].update({"b_u_v": dz.b_u_v, "b_l_v": dz.b_l_v})
    return out


def _limp_home(content: Content, unit: UnitParams, temperature_c: float) -> Content:
    out = copy.deepcopy(content)
    out["dead_zone"]["limp_home_deg"] = unit.limp_home_deg
    return out


def _band(content: Content, unit: UnitParams, temperature_c: float) -> Content:
    out = copy.deepcopy(content)
    out["dead_zone"]["overlap_band_deg"] = max(unit.overlap_deg / 2.0, 0.05)
    return out


def _all(content: Content, unit: UnitParams, temperature_c: float) -> Content:
    every = tuple(k for keys in PHYSICS_GROUPS.values() for k in keys)
    out = _with_physics(every)(content, unit, temperature_c)
    return _band(
        _limp_home(_edges(out, unit, temperature_c), unit, temperature_c), unit, temperature_c
    )


VARIANTS: dict[str, Callable[[Content, UnitParams, float], Content]] = {
    **{f"pm.{name}": _with_physics(keys) for name, keys in PHYSICS_GROUPS.items()},
    "pm.all": _with_physics(tuple(k for keys in PHYSICS_GROUPS.values() for k in keys)),
    "dz.edges": _edges,
    "dz.limp_home": _limp_home,
    "dz.band": _band,
    "all": _all,
}


def battery_score(content: Content, address: str, noise_seed: int, temperature_c: float) -> int:
    content = copy.deepcopy(content)
    content["controller"].pop("gains", None)  # the swapped model designs other gains
    driver = SimulatedThrottle(address, seed=noise_seed + 1, temperature_c=temperature_c)
    return run_battery(driver, law_from_content(content)).passed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--units", type=int, default=6)
    ap.add_argument("--temperatures", default="-40,20,120")
    ap.add_argument("--noise-seed", type=int, default=3)
    ap.add_argument("--groups", default=",".join(VARIANTS))
    args = ap.parse_args()
    groups = ["measured", *[g for g in args.groups.split(",") if g]]
    temps = [float(t) for t in args.temperatures.split(",")]
    label = "development" if is_development_seed(args.seed) else "report"
    print(f"spread seed {args.seed} ({label} seed); noise seed {args.noise_seed}")
    print("battery steps passed of 16; the columns after 'measured' swap ONE group for the truth")
    print(f"{'unit':<14} {'T':>5} " + " ".join(f"{g[:11]:>11}" for g in groups))
    totals = dict.fromkeys(groups, 0)
    full = dict.fromkeys(groups, 0)
    n = 0
    t0 = time.perf_counter()
    for i in range(args.units):
        address = f"spread:{args.seed}:{i}"
        unit = draw_unit(args.seed, i)
        for t in temps:
            driver = SimulatedThrottle(address, seed=args.noise_seed, temperature_c=t)
            content = commission(driver, verify=False).content
            row = []
            for g in groups:
                variant = content if g == "measured" else VARIANTS[g](content, unit, t)
                score = battery_score(variant, address, args.noise_seed, t)
                totals[g] += score
                full[g] += score == 16
                row.append(score)
            n += 1
            print(f"{address:<14} {t:>5.0f} " + " ".join(f"{s:>11d}" for s in row), flush=True)
    print(f"{'steps':<20} " + " ".join(f"{totals[g] / (16 * n):>10.1%} " for g in groups))
    print(f"{'pairs 16/16':<20} " + " ".join(f"{full[g]:>5d}/{n:<5d}" for g in groups))
    print(f"wall {time.perf_counter() - t0:.0f} s")


if __name__ == "__main__":
    main()
