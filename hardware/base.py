"""The driver interface every throttle driver implements, its sample record and its errors.

A driver turns "one sample" into I/O: ``read()`` the sensors, ``write()`` a motor
command, ``disable()`` (the safe state: motor off, the springs return the plate to
limp-home) and ``enable()``. Lockstep drivers (the simulator, the simulated CAN bench
box) also advance time with ``step()``; real-time drivers advance with the wall clock.
"""

from __future__ import annotations

import abc
import enum
from typing import NamedTuple, Protocol


class FaultFlag(enum.IntFlag):
    """Fault bits a driver reports in each sample (what the hardware can see)."""

    NONE = 0
    SENSOR1_OUT_OF_RANGE = enum.auto()
    SENSOR2_OUT_OF_RANGE = enum.auto()
    OVERCURRENT = enum.auto()
    SUPPLY_LOW = enum.auto()
    BUS_CRC = enum.auto()
    BUS_COUNTER = enum.auto()
    BUS_TIMEOUT = enum.auto()
    DRIVER_DISABLED = enum.auto()


class Sample(NamedTuple):
    """One sample of a throttle unit as a driver reads it.

    A named tuple rather than a frozen dataclass: a realtime loop builds one per unit
    every millisecond, and a tuple is built in a tenth of the time.

    Attributes
    ----------
    t_s : time of the sample [s]
    sensor1_v, sensor2_v : potentiometer readings after the ADC [V] (sensor 2 has the
        opposite slope)
    sensor1_deg, sensor2_deg : the same readings converted with the driver's nominal
        sensor scaling [deg]
    current_a : motor current [A]
    supply_v : supply voltage [V]
    applied_v : motor voltage actually applied during the previous sample [V]
    faults : fault bits the driver itself detected
    """

    t_s: float
    sensor1_v: float
    sensor2_v: float
    sensor1_deg: float
    sensor2_deg: float
    current_a: float
    supply_v: float
    applied_v: float
    faults: FaultFlag = FaultFlag.NONE


class DriverError(Exception):
    """Base class of every error a driver raises."""


class NotConnectedError(DriverError):
    """The driver is not connected to a unit (or the connection was lost)."""


class DriverDisabledError(DriverError):
    """A motor command was written while the driver is disabled (safe state)."""


class LimitError(DriverError, ValueError):
    """A command is outside the unit's limits; the message names the value and limit."""


class BusError(DriverError):
    """A bus-level failure: bad CRC, alive-counter jump, timeout, lost frames."""


class ThrottleDriver(abc.ABC):
    """One throttle unit, one sample at a time.

    ``write()`` returns the voltage that will actually be applied after limits
    (saturation at the unit's voltage limit and the supply voltage). Writing while
    disabled raises :class:`DriverDisabledError`; ``disable()`` never raises.
    """

    #: sample period [s]
    period_s: float = 1e-3

    @abc.abstractmethod
    def read(self) -> Sample:
        """Read the current sample (sensors, current, supply, faults)."""

    @abc.abstractmethod
    def write(self, voltage_v: float) -> float:
        """Command a motor voltage for the next sample; returns the applied voltage."""

    @abc.abstractmethod
    def disable(self) -> None:
        """Motor off (safe state). Never raises."""

    @abc.abstractmethod
    def enable(self) -> None:
        """Allow motor commands again."""

    @property
    @abc.abstractmethod
    def enabled(self) -> bool:
        """True when motor commands are applied."""

    def step(self) -> None:  # noqa: B027 - optional for real-time drivers
        """Advance exactly one sample (lockstep drivers); real-time drivers do nothing."""

    def close(self) -> None:
        """Release the connection; the unit is left disabled."""
        self.disable()


class LockstepDriver(Protocol):
    """What a lockstep procedure needs of a unit: read, write, step.

    Every :class:`ThrottleDriver` with a ``step()`` that advances time is one; so are
    the wrappers that count or record what passes through (jobs, stage timing).
    """

    def read(self) -> Sample: ...
    def write(self, voltage_v: float) -> float: ...
    def step(self) -> None: ...


_REGISTRY: dict[str, type[ThrottleDriver]] = {}


def register_driver(name: str, cls: type[ThrottleDriver]) -> None:
    """Register a driver class under a name (``simulated``, ``can``, ...)."""
    if name in _REGISTRY and _REGISTRY[name] is not cls:
        raise ValueError(f"driver name {name!r} is already registered")
    _REGISTRY[name] = cls


def driver_class(name: str) -> type[ThrottleDriver]:
    """The driver class registered as ``name``; ``KeyError`` names the known ones."""
    try:
        return _REGISTRY[name]
    except KeyError:
        known = ", ".join(sorted(_REGISTRY)) or "none"
        raise KeyError(f"unknown driver {name!r}; known drivers: {known}") from None


def driver_names() -> list[str]:
    """Names of the registered drivers."""
    return sorted(_REGISTRY)
