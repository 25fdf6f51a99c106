"""The seeds ThrottleLab's procedures were developed and tuned on, in one place.

Figures reported as generalisation (closing notes, README) come from other seeds; the
campaign and benchmark scripts refuse to call a development seed a report seed.
"""

from __future__ import annotations

#: spread seeds whose units the commissioning and the laws were tuned on (7373 and 8484:
#: the Kalman position recovery's swing rule was chosen on them)
DEVELOPMENT_SPREAD_SEEDS = (0, 11, 404, 7373, 8484)
#: noise seeds of the simulated units during that tuning
DEVELOPMENT_NOISE_SEEDS = (1, 3, 5, 6, 7)
#: spread seeds for reported figures (never tuned on)
REPORT_SPREAD_SEEDS = (101, 202, 303)


def is_development_seed(seed: int) -> bool:
    return seed in DEVELOPMENT_SPREAD_SEEDS
