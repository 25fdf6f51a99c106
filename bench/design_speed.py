"""Design cost: the frequency response and a law built from a parameter set.

Prints, in one run: ``evaluate_ss`` on the default 3000-point grid against the naive
per-frequency solve it replaced (ratio, and whether the results are identical); and the
time to build the pinned ``tuned-current`` set's law without and with the resistance
schedule (its designs at every scheduled armature resistance).

.venv/bin/python bench/design_speed.py [REPEATS]
"""

from __future__ import annotations

import copy
import json
import sys
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

from app.threads import limit_blas_threads

limit_blas_threads()

from core.control.spec import law_from_content  # noqa: E402
from core.design.loop import default_frequencies  # noqa: E402
from core.design.model import evaluate_ss  # noqa: E402

CONTENT = Path(__file__).resolve().parents[1] / "tests/core/control/pinned/pinned_content.json"


def naive_evaluate_ss(a, b, c, d, h_s, w):  # type: ignore[no-untyped-def]
    """The baseline: one solve per frequency."""
    eye = np.eye(a.shape[0])
    out = np.empty(w.shape, dtype=np.complex128)
    for i, z in enumerate(np.exp(1j * w * h_s)):
        out[i] = (c @ np.linalg.solve(z * eye - a, b))[0, 0] + d
    return out


def best_of(repeats: int, fn) -> float:  # type: ignore[no-untyped-def]
    times = []
    for _ in range(repeats):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return min(times)


def main() -> None:
    repeats = int(sys.argv[1]) if len(sys.argv) > 1 else 5
    content = json.loads(CONTENT.read_text())
    content["controller"].pop("gains", None)
    law = law_from_content(content)
    a, b = law.above.model.A, law.above.model.B
    c, d = law.above.model.C, 0.0
    w = default_frequencies(1e-3)
    fast = best_of(repeats, lambda: evaluate_ss(a, b, c, d, 1e-3, w))
    slow = best_of(repeats, lambda: naive_evaluate_ss(a, b, c, d, 1e-3, w))
    same = np.array_equal(evaluate_ss(a, b, c, d, 1e-3, w), naive_evaluate_ss(a, b, c, d, 1e-3, w))
    print(f"evaluate_ss, {w.size} frequencies: {fast * 1e3:.2f} ms, per-frequency solve "
          f"{slow * 1e3:.2f} ms, ratio {slow / fast:.1f}x, identical: {same}")  # fmt: skip
    for track in (False, True):
        variant = copy.deepcopy(content)
        variant["controller"]["settings"]["track_resistance"] = track
        t = best_of(repeats, lambda v=variant: law_from_content(v))
        label = "with the resistance schedule" if track else "without tracking"
        print(f"law_from_content (tuned-current) {label}: {t * 1e3:.0f} ms")


if __name__ == "__main__":
    main()
