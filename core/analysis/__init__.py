"""Analyses a calibration engineer runs before approving a parameter set.

``describing``: describing functions of dead-zone compensation with an offset;
``limit_cycle``: G = P/(1 + P·C) and its intersections with −1/N(A).
"""

from core.analysis.describing import (
    DescribingFunctionError,
    HardCompensationOffset,
    SoftCompensationOffset,
)
from core.analysis.limit_cycle import (
    ClosedLoopGain,
    LimitCycle,
    LimitCycleAnalysis,
    closed_loop_gain,
    find_limit_cycles,
    frequency_response,
)

__all__ = [
    "ClosedLoopGain",
    "DescribingFunctionError",
    "HardCompensationOffset",
    "LimitCycle",
    "LimitCycleAnalysis",
    "SoftCompensationOffset",
    "closed_loop_gain",
    "find_limit_cycles",
    "frequency_response",
]
