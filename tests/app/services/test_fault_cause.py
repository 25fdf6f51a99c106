"""The fault banner's cause: the stall that latched the fault, not a later one."""

from __future__ import annotations

from dataclasses import dataclass

from app.services.runtime import STALL_CAUSE_SLACK_S, causing_stall


@dataclass
class Stall:
    wall_time_s: float


def test_the_cause_is_the_last_stall_up_to_the_latch() -> None:
    stalls = [Stall(100.0), Stall(105.2), Stall(113.0)]  # 113: while latched, motor off
    assert causing_stall(stalls, 105.0) is stalls[1]  # recorded just after the latch
    assert causing_stall(stalls, 105.2 - STALL_CAUSE_SLACK_S - 0.1) is stalls[0]
    assert causing_stall(stalls, None) is stalls[-1]  # latch time unknown: the latest
    assert causing_stall(stalls, 50.0) is stalls[-1]  # none before it: the latest
    assert causing_stall([], 105.0) is None
