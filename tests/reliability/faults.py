"""Fault injections on a lockstep runtime worker, with their detection times in samples.

Each scenario starts a fresh lockstep :class:`~app.runtime.UnitRuntime` on the simulated
unit (or the simulated CAN bench box for bus faults), brings it to an operating point,
injects one SPEC §6 fault at a known tick and runs on. From the telemetry ring it reads
the onset (the first sample in which the fault is physically there, found from the data
or the injection tick, not from the supervisor) and the first sample with the fault
latched, and checks that the motor is off from then on and stays off until a reset.

Used by ``tests/app/runtime/test_safety.py`` and ``bench/reliability_report.py``.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from app.runtime import (
    DriverSpec,
    LawSpec,
    RuntimeCommandError,
    RuntimeConfig,
    RuntimeFault,
    UnitRuntime,
)
from core.identification.signals import constant, steps
from hardware.base import FaultFlag
from hardware.can import FaultPlan, FaultyBus

H_S = 1e-3
#: 5 % of the sensor range -0.5..90 deg (SPEC §6)
DISAGREEMENT_DEG = 0.05 * 90.5
#: 10 %angle (SPEC §1: 100 %angle = 90 deg)
JAM_ERROR_DEG = 9.0
P_LAW = LawSpec("tests.app.runtime.laws:make_p_law", {"kp_v_per_deg": 0.05, "bias_v": 1.1})


@dataclass(frozen=True)
class FaultOutcome:
    """What one injection showed (ticks are ring indices)."""

    kind: str
    expected: str  # the RuntimeFault bit that must latch
    onset_tick: int
    detected_tick: int | None  # first sample with any fault latched (motor off)
    kind_tick: int | None  # first sample with the expected bit latched
    limit_samples: int  # allowed detection time after the onset
    min_samples: int  # and the least (a jam must not trip before its time)
    motor_off_after: bool  # applied 0 V and driver disabled from the detection on
    stays_off: bool  # a mode change is refused until reset, and works after it
    message: str

    @property
    def detection_samples(self) -> int | None:
        return None if self.kind_tick is None else self.kind_tick - self.onset_tick

    @property
    def detection_ms(self) -> float | None:
        n = self.detection_samples
        return None if n is None else n * H_S * 1e3

    @property
    def ok(self) -> bool:
        n = self.detection_samples
        return (
            n is not None
            and self.min_samples <= n <= self.limit_samples
            and self.detected_tick is not None
            and self.detected_tick <= self.kind_tick  # type: ignore[operator]
            and self.motor_off_after
            and self.stays_off
        )


def _config(driver: DriverSpec, law: LawSpec = P_LAW) -> RuntimeConfig:
    return RuntimeConfig(driver=driver, law=law, pacing="lockstep", ring_capacity=1 << 13)


def _sim(seed: int = 7) -> DriverSpec:
    return DriverSpec("simulated", {"unit": "nominal", "seed": seed})


def _finish(
    rt: UnitRuntime,
    kind: str,
    expected: RuntimeFault,
    onset: int,
    limit: int,
    minimum: int = 0,
    cause_clears: bool = True,
) -> FaultOutcome:
    recs, _, _ = rt.reader().read_since(0)
    faults = recs["runtime_faults"]
    any_idx = np.nonzero(faults)[0]
    kind_idx = np.nonzero(faults & int(expected))[0]
    detected = int(any_idx[0]) if any_idx.size else None
    kind_tick = int(kind_idx[0]) if kind_idx.size else None
    motor_off = False
    if detected is not None:
        after = recs[detected:]
        motor_off = bool(
            np.all(after["applied_v"] == 0.0)
            and np.all(after["driver_faults"][1:] & FaultFlag.DRIVER_DISABLED)
            and np.all(after["mode"] == 0)
        )
    status = rt.status()
    message = str(status["fault_message"])
    stays_off = False
    try:
        rt.set_mode("voltage")
    except RuntimeCommandError as exc:
        stays_off = "reset_fault" in str(exc)
    rt.run_ticks(50)
    tail, _ = rt.reader().latest(50)
    stays_off = stays_off and bool(np.all(tail["applied_v"] == 0.0))
    if cause_clears:
        # the operator's reset (after the cause is gone) lets the unit run again
        rt.request("inject", method="clear_faults")
        rt.run_ticks(20)  # debounce counters see healthy samples
        rt.reset_fault()
        rt.set_voltage(0.0)
        rt.set_mode("voltage")
        rt.run_ticks(20)
        stays_off = stays_off and rt.status()["faults"] == 0 and rt.status()["driver_enabled"]
    else:
        # a reset while the cause persists latches again at once: still motor off
        rt.reset_fault()
        rt.run_ticks(20)
        st = rt.status()
        stays_off = stays_off and st["faults"] & int(expected) and not st["driver_enabled"]
    return FaultOutcome(
        kind, expected.name or "", onset, detected, kind_tick, limit, minimum, motor_off,
        stays_off, message,
    )  # fmt: skip


def _sensor(kind: str, sensor: int) -> FaultOutcome:
    with UnitRuntime(_config(_sim())) as rt:
        rt.set_reference(30.0)
        rt.set_mode("closed_loop")
        rt.run_ticks(300)
        rt.request("inject", method="inject_sensor_fault", args=[sensor, kind])
        rt.run_ticks(100)
        expected = RuntimeFault.SENSOR_RANGE
        # 5 ms debounce + at most one sample (SPEC §6)
        return _finish(rt, f"sensor{sensor}_{kind}", expected, 300, 6)


def _drift(sensor: int = 2, rate_v_per_s: float = 5.0) -> FaultOutcome:
    with UnitRuntime(_config(_sim())) as rt:
        rt.set_reference(40.0)
        rt.set_mode("closed_loop")
        rt.run_ticks(300)
        rt.request("inject", method="inject_sensor_fault", args=[sensor, "drift", rate_v_per_s])
        rt.run_ticks(600)
        recs, _, _ = rt.reader().read_since(0)
        # onset from the data: the disagreement passes 5 % of range for good (noise makes
        # it flicker across the limit first; a flicker is not yet the fault)
        gap = np.abs(recs["sensor1_deg"] - recs["sensor2_deg"])
        beyond = gap > DISAGREEMENT_DEG
        first_beyond = int(np.nonzero(beyond)[0][0])
        window = beyond[first_beyond : first_beyond + 40]
        onset = (
            first_beyond + int(np.nonzero(~window)[0].max()) + 1
            if not window.all()
            else first_beyond
        )
        return _finish(rt, f"sensor{sensor}_drift", RuntimeFault.PLAUSIBILITY, onset, 6)


def _jam() -> FaultOutcome:
    # a gentle P law: the stalled motor's current stays below the 5 A limit (a stiff law
    # would trip OVERCURRENT first, which is right but not the fault under test)
    with UnitRuntime(_config(_sim())) as rt:
        rt.set_reference(25.0)
        rt.set_mode("closed_loop")
        rt.run_ticks(500)
        rt.request("inject", method="jam")
        rt.set_reference(45.0)  # the jammed plate cannot follow: error 20 deg
        rt.run_ticks(1300)
        recs, _, _ = rt.reader().read_since(0)
        err = np.abs(recs["reference_deg"] - recs["sensor1_deg"])
        onset = int(np.nonzero(err > JAM_ERROR_DEG)[0][0])
        # > 1 s of error: 1000 samples after the onset, one sample of slack
        return _finish(rt, "jam", RuntimeFault.JAM, onset, 1001, minimum=1000)


def _bus(kind: str) -> FaultOutcome:
    at = 400
    plan = {
        "bus_timeout": FaultPlan(stop_after=at),
        "bus_crc": FaultPlan(corrupt={at}),
        "bus_counter": FaultPlan(counter_jump={at: 3}),
    }[kind]
    wrapper = functools.partial(FaultyBus, plan=plan)
    driver = DriverSpec("simulated-can", {"unit": "nominal", "seed": 7, "box_bus_wrapper": wrapper})
    with UnitRuntime(_config(driver)) as rt:
        rt.set_reference(30.0)
        rt.set_mode("closed_loop")
        rt.run_ticks(at + 50)
        # the box's frame `at` is the status read in tick `at` (a stopped box: the first
        # missing one); the driver's E2E check rejects a bad frame at once and declares a
        # timeout after 3 periods without a valid frame
        return _finish(rt, kind, RuntimeFault.BUS, at, 3, cause_clears=kind != "bus_timeout")


def _reference_limit() -> FaultOutcome:
    with UnitRuntime(_config(_sim())) as rt:
        rt.run_ticks(100)
        # an experiment whose reference leaves the travel: refused at once by the supervisor
        rt.start_experiment(steps([30.0, 95.0], 0.2), target="reference")
        rt.run_ticks(500)
        return _finish(rt, "reference_limit", RuntimeFault.LIMIT, 100 + 200, 0)


def _voltage_limit() -> FaultOutcome:
    with UnitRuntime(_config(_sim())) as rt:
        rt.run_ticks(100)
        rt.start_experiment(constant(12.5, 0.1), target="voltage")
        rt.run_ticks(100)
        return _finish(rt, "voltage_limit", RuntimeFault.LIMIT, 100, 0)


def _supply_drop() -> FaultOutcome:
    with UnitRuntime(_config(_sim())) as rt:
        rt.set_reference(30.0)
        rt.set_mode("closed_loop")
        rt.run_ticks(200)
        rt.request("inject", method="drop_supply", args=[6.0])
        rt.run_ticks(50)
        # the driver flags SUPPLY_LOW; the loop debounces driver faults over 5 samples
        return _finish(rt, "supply_drop", RuntimeFault.DRIVER_FAULT, 200, 5)


SCENARIOS: dict[str, Callable[[], FaultOutcome]] = {
    "sensor1_open": functools.partial(_sensor, "open", 1),
    "sensor1_short": functools.partial(_sensor, "short", 1),
    "sensor2_open": functools.partial(_sensor, "open", 2),
    "sensor2_short": functools.partial(_sensor, "short", 2),
    "sensor2_drift": _drift,
    "jam": _jam,
    "bus_timeout": functools.partial(_bus, "bus_timeout"),
    "bus_crc": functools.partial(_bus, "bus_crc"),
    "bus_counter": functools.partial(_bus, "bus_counter"),
    "reference_limit": _reference_limit,
    "voltage_limit": _voltage_limit,
    "supply_drop": _supply_drop,
}


def run_all(names: list[str] | None = None) -> list[FaultOutcome]:
    """Run the named scenarios (default all) one after the other."""
    return [SCENARIOS[name]() for name in (names or list(SCENARIOS))]
