"""Helpers for the CAN tests: a simulated pair with fault injection, a lockstep loop."""

from __future__ import annotations

from dataclasses import dataclass

from hardware.base import Sample
from hardware.can.inject import FaultPlan, FaultyBus
from hardware.can.virtual import SimulatedCanThrottle, make_simulated_can_pair


@dataclass(frozen=True)
class Period:
    """What one lockstep period showed: the driver's sample and the box's state."""

    k: int
    sample: Sample
    driver_latched: bool  # after this period's step
    box_safe: bool  # after this period's step
    box_motor_on: bool  # motor applied during this period (k → k+1)
    box_applied_v: float  # voltage the simulated unit saw during k → k+1


def make_pair(
    command_plan: FaultPlan | None = None,
    status_plan: FaultPlan | None = None,
    **options: object,
) -> SimulatedCanThrottle:
    def wrap(plan: FaultPlan | None):  # type: ignore[no-untyped-def]
        return None if plan is None else (lambda bus: FaultyBus(bus, plan))

    driver, _ = make_simulated_can_pair(
        "nominal",
        seed=0,
        driver_bus_wrapper=wrap(command_plan),
        box_bus_wrapper=wrap(status_plan),
        **options,  # type: ignore[arg-type]
    )
    return driver


def run(driver: SimulatedCanThrottle, n: int, voltage_v: float = 2.0) -> list[Period]:
    """``n`` periods of read → write → step, recording both sides."""
    out = []
    for k in range(n):
        sample = driver.read()
        driver.write(voltage_v)
        driver.step()
        out.append(
            Period(
                k,
                sample,
                driver.fault_latched,
                driver.box.safe,
                driver.box.motor_enabled,
                driver.box.last_sample.applied_v if driver.box.last_sample else 0.0,
            )
        )
    return out
