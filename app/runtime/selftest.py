"""The limp-home self-test a worker runs before it reports ready (SPEC §6).

Motor off; the springs must bring the plate into ``limp_home_deg ± band`` within the
timeout (:class:`core.safety.LimpHomeTest`). In realtime pacing the samples are paced
at the period on the wall clock (a real unit moves in real time); in lockstep they are
stepped as fast as possible. A failure refuses the connection: the worker reports a
start-up error with the reason and exits.
"""

from __future__ import annotations

import time

from app.runtime.protocol import RuntimeConfig
from core.safety import LimpHomeResult, LimpHomeTest, LimpHomeTestConfig, SelfTestState
from hardware.base import ThrottleDriver

#: without a measured limp-home the plate must come home within the data sheet's
#: manufacturing tolerance of its nominal position (SPEC §4: θ0 ±1.5°) plus the band
DATASHEET_LIMP_HOME_BAND_DEG = 2.0


def limp_home_target(config: RuntimeConfig) -> tuple[float, float]:
    """(limp-home, band) the self-test checks against: the unit's measured limp-home (its
    approved set's) with the configured band, else the data sheet's nominal position
    with its manufacturing tolerance. The driver's own record of the unit is never read:
    on a real bench there is none, and on the simulator it is the truth."""
    if config.limp_home_deg is not None:
        return float(config.limp_home_deg), config.limp_home_band_deg
    from core.calibration import DATASHEET

    return DATASHEET.limp_home_deg, max(config.limp_home_band_deg, DATASHEET_LIMP_HOME_BAND_DEG)


def run_limp_home_self_test(config: RuntimeConfig, driver: ThrottleDriver) -> LimpHomeResult:
    """Motor off, then read (and step) until the plate is home or the time is up."""
    limp_home_deg, band_deg = limp_home_target(config)
    test = LimpHomeTest(
        LimpHomeTestConfig(
            limp_home_deg=limp_home_deg,
            band_deg=band_deg,
            timeout_s=config.limp_home_timeout_s,
            period_s=config.period_s,
        ),
        config.supervisor_config(),
    )
    driver.disable()
    realtime = config.pacing == "realtime"
    period_ns = round(config.period_s * 1e9)
    deadline = time.perf_counter_ns()
    state = SelfTestState.RUNNING
    while state is SelfTestState.RUNNING:
        s = driver.read()
        state = test.update(s.sensor1_deg, s.sensor2_deg)
        driver.step()
        if realtime and state is SelfTestState.RUNNING:
            deadline += period_ns
            remaining = deadline - time.perf_counter_ns()
            if remaining > 0:
                time.sleep(remaining * 1e-9)
    return test.result()
