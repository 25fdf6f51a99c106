"""Cost of one control tick: the compiled runtime law against a straightforward numpy
implementation of the same law (same designs, same compensation), in the same run.

Prints median and p99 over 100 000 ticks for both and the ratio.
Run: .venv/bin/python bench/control_tick.py
"""

from __future__ import annotations

import time

import numpy as np

from core.control import DeadZone
from core.control.factory import thesis_law


class NumpyLaw:
    """The same gain-scheduled LQG with hard compensation, written with numpy arrays."""

    def __init__(self, law) -> None:  # type: ignore[no-untyped-def]
        self.phi, self.gam, self.co = law._phi, law._gam, law._co
        self.kk, self.ll = law._kk, law._ll
        self.dz = law.dead_zone
        m = self.phi.shape[1]
        self.xh = np.zeros((2, m))
        self.xi = np.zeros(2)
        self.h = 1e-3

    def update(self, y: float, r: float) -> float:
        yr, rr = y - self.dz.dzpos_deg, r - self.dz.dzpos_deg
        n = self.phi.shape[1] - 1
        region = 0 if yr >= 0 else 1
        u = -(self.ll[:, :n] * self.xh[:, :n]).sum(axis=1) - self.ll[:, n] * self.xi
        comp = self.dz.b_u_v if region == 0 else self.dz.b_l_v
        v = float(np.clip(u[region] + comp, -12.0, 12.0))
        u_lin = v - comp
        self.xi += (u - u_lin) / self.ll[:, n] + self.h * (rr - yr)
        e = yr - (self.co * self.xh).sum(axis=1)
        self.xh = (
            np.einsum("jkq,jq->jk", self.phi, self.xh) + self.gam * u_lin + self.kk * e[:, None]
        )
        return v


def timed(fn, n: int) -> np.ndarray:  # type: ignore[no-untyped-def]
    out = np.empty(n)
    rng = np.random.default_rng(0)
    ys = 20.0 + 0.05 * rng.standard_normal(n)
    pc = time.perf_counter_ns
    for k in range(n):
        t0 = pc()
        fn(float(ys[k]), 21.0)
        out[k] = pc() - t0
    return out / 1000.0


def main() -> None:
    n = 100_000
    law = thesis_law(DeadZone(1.05, -1.2, 17.5))
    law.reset(20.0)
    law.update(20.0, 21.0)  # compile
    fast = timed(law.update, n)
    ref = NumpyLaw(law)
    slow = timed(ref.update, n)
    for name, a in (("runtime law (numba tick)", fast), ("numpy implementation", slow)):
        print(f"{name:<26} median {np.median(a):7.2f} µs   p99 {np.percentile(a, 99):7.2f} µs")
    print(f"ratio numpy / runtime: median {np.median(slow) / np.median(fast):.1f}x")


if __name__ == "__main__":
    main()
