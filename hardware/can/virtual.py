"""The unit type "simulated over CAN": the simulated bench box and the CAN driver on
python-can's ``virtual`` interface, in one process, in lockstep.

:func:`make_simulated_can_pair` builds a :class:`SimulatedCanThrottle` (a
:class:`CanThrottleDriver` whose ``step()`` also steps its box) and its
:class:`SimulatedBenchBox` on a fresh virtual channel, so the whole CAN path (encode,
CRC, bus, receiver checks, decode) runs end to end deterministically. The virtual buses
keep the senders' timestamps (lockstep time), so late frames are seen as late.
"""

from __future__ import annotations

import itertools
import os
from collections.abc import Callable
from typing import Any

import can

from core.plant import UnitParams
from hardware.can.benchbox import SimulatedBenchBox
from hardware.can.driver import CanBus, CanThrottleDriver
from hardware.simulated import SimulatedThrottle

_CHANNELS = itertools.count()

BusWrapper = Callable[[CanBus], CanBus]


def virtual_channel_name(prefix: str = "throttlelab") -> str:
    """A virtual channel name no other pair in this process uses."""
    return f"{prefix}-{os.getpid()}-{next(_CHANNELS)}"


def open_virtual_bus(channel: str) -> can.BusABC:
    """A handle on a virtual channel that keeps the senders' timestamps."""
    return can.Bus(
        interface="virtual",
        channel=channel,
        receive_own_messages=False,
        preserve_timestamps=True,
    )


class SimulatedCanThrottle(CanThrottleDriver):
    """A simulated unit reached over the CAN path (registered as ``simulated-can``).

    Takes the same first arguments as :class:`SimulatedThrottle`; ``step()`` sends this
    period's command, steps the bench box one sample and takes in its status.

    Parameters
    ----------
    unit : a unit, its address, or a ready :class:`SimulatedThrottle` (to inject its faults)
    seed, temperature_c, noise, start_deg : of the simulated unit (as
        :class:`SimulatedThrottle`; ignored when ``unit`` is one)
    channel : virtual channel name; default a fresh one
    driver_bus_wrapper, box_bus_wrapper : wrap either side's bus (fault injection)
    command_latency_periods : see :class:`SimulatedBenchBox`
    timeout_periods : both sides' timeout
    max_age_periods : both sides' limit on a frame's age (lockstep time)
    """

    def __init__(
        self,
        unit: SimulatedThrottle | UnitParams | str = "nominal",
        *,
        seed: int = 0,
        temperature_c: float = 20.0,
        noise: bool = True,
        start_deg: float | None = None,
        channel: str | None = None,
        driver_bus_wrapper: BusWrapper | None = None,
        box_bus_wrapper: BusWrapper | None = None,
        command_latency_periods: int = 0,
        timeout_periods: int = 3,
        max_age_periods: float = 1.0,
        **driver_options: Any,
    ) -> None:
        self.channel = channel or virtual_channel_name()
        driver_bus: CanBus = open_virtual_bus(self.channel)
        box_bus: CanBus = open_virtual_bus(self.channel)
        if driver_bus_wrapper is not None:
            driver_bus = driver_bus_wrapper(driver_bus)
        if box_bus_wrapper is not None:
            box_bus = box_bus_wrapper(box_bus)
        if not isinstance(unit, SimulatedThrottle):
            unit = SimulatedThrottle(
                unit, seed=seed, temperature_c=temperature_c, noise=noise, start_deg=start_deg
            )
        self.box = SimulatedBenchBox(
            box_bus,
            unit,
            timeout_periods=timeout_periods,
            max_age_periods=max_age_periods,
            command_latency_periods=command_latency_periods,
        )
        self._driver_bus_handle = driver_bus
        super().__init__(
            driver_bus,
            unit=self.box.unit,
            lockstep=True,
            timeout_periods=timeout_periods,
            max_age_periods=max_age_periods,
            node=self.box,
            codec=self.box.codec,
            **driver_options,
        )

    @property
    def sim(self) -> SimulatedThrottle:
        """The simulated unit inside the box (truth, fault injection)."""
        return self.box.sim

    def close(self) -> None:
        if not self._closed:
            super().close()
            self._driver_bus_handle.shutdown()


def make_simulated_can_pair(
    unit: SimulatedThrottle | UnitParams | str = "nominal", seed: int = 0, **options: Any
) -> tuple[SimulatedCanThrottle, SimulatedBenchBox]:
    """The driver and the bench box of one simulated unit on a fresh virtual channel.

    ``options`` go to :class:`SimulatedCanThrottle` (``temperature_c``, ``channel``, the
    bus wrappers, ``command_latency_periods``, ...). The driver's ``step()`` steps the
    box; close the driver to close both.
    """
    driver = SimulatedCanThrottle(unit, seed=seed, **options)
    return driver, driver.box
