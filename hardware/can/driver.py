"""``CanThrottleDriver``: the throttle driver interface over a bench box on any CAN bus.

The bus is any python-can bus: pass a ``can.BusABC``, or leave it out and give
python-can's own configuration as keyword arguments (``interface=``, ``channel=``,
``bitrate=``, ...). Without them python-can reads ``CAN_INTERFACE``, ``CAN_CHANNEL``,
``CAN_BITRATE`` and its config file, so socketcan, PCAN, Vector, Kvaser and the rest
work without code changes.

``write()`` sends a ``ThrottleCommand`` with the next alive counter and its CRC;
``read()`` drains the received ``ThrottleStatus`` frames and returns the latest valid
one as a :class:`~hardware.base.Sample`. Every frame is checked (CRC, counter step,
freshness, see :mod:`hardware.can.e2e`); any failure, no valid frame for 3 periods, or
the box reporting its own bus fault latches the driver in the safe state: it sends
``MotorEnable = 0`` with 0 V from then on and reports the fault bits in every sample
until :meth:`CanThrottleDriver.reset_fault`. Nothing in the hot path raises.

Time: in lockstep the period is counted in ``step()`` calls and outgoing frames are
stamped with that time; in real time the injectable ``clock`` (default
``time.perf_counter``) measures the timeout and frame timestamps are only compared
with each other.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from typing import Any, Protocol

import can

from core.plant import UnitParams, resolve_unit
from hardware.base import DriverDisabledError, FaultFlag, NotConnectedError, Sample, ThrottleDriver
from hardware.can.codec import STATUS_FAULTS, BoxFault, CodecError, Command, Status, ThrottleCodec
from hardware.can.e2e import E2EReceiver, Supervision

#: the largest voltage the command frame can carry [V]
COMMAND_LIMIT_V = 16.0
_BUS_FLAGS = FaultFlag.BUS_CRC | FaultFlag.BUS_COUNTER | FaultFlag.BUS_TIMEOUT


class CanBus(Protocol):
    """What the bench nodes need of a bus (a ``can.BusABC`` or a wrapper around one)."""

    def send(self, msg: can.Message, timeout: float | None = None) -> None: ...

    def recv(self, timeout: float | None = None) -> can.Message | None: ...

    def shutdown(self) -> None: ...


class LockstepNode(Protocol):
    """Something the driver advances in lockstep with itself (the simulated box)."""

    def step(self) -> None: ...

    def close(self) -> None: ...


class CanThrottleDriver(ThrottleDriver):
    """A throttle unit behind a bench box, over CAN.

    Parameters
    ----------
    bus : a python-can bus (or wrapper); ``None`` opens ``can.Bus(**bus_config)``
    unit : the unit (or its address) whose ADC range and nominal sensor scaling turn raw
        counts into volts and degrees, and whose voltage limit saturates commands
    lockstep : count periods in ``step()`` calls (simulation) instead of wall time
    clock : real-time clock [s] (injectable for tests)
    timeout_periods : no valid status for this many periods is a fault (SPEC: 3)
    max_age_periods : a status older than this on arrival is late (only meaningful when
        the bus stamps frames on the driver's clock, as the lockstep virtual bus does)
    jitter_s : real-time allowance on the timeout [s]
    connect_timeout_s : wait this long in the constructor for a first status frame and
        raise :class:`NotConnectedError` if none comes (0: don't wait)
    node : a lockstep node stepped inside ``step()`` (the simulated bench box)
    bus_config : python-can configuration for ``can.Bus`` when ``bus`` is ``None``
    """

    period_s = 1e-3

    def __init__(
        self,
        bus: CanBus | None = None,
        *,
        unit: UnitParams | str = "nominal",
        lockstep: bool = False,
        clock: Callable[[], float] = time.perf_counter,
        timeout_periods: int = 3,
        max_age_periods: float | None = None,
        jitter_s: float | None = None,
        connect_timeout_s: float = 0.0,
        node: LockstepNode | None = None,
        codec: ThrottleCodec | None = None,
        **bus_config: Any,
    ) -> None:
        self.unit = resolve_unit(unit) if isinstance(unit, str) else unit
        self.codec = codec or ThrottleCodec()
        self.period_s = self.codec.period_s
        self._owns_bus = bus is None
        self.bus: CanBus = can.Bus(**bus_config) if bus is None else bus
        self.lockstep = bool(lockstep)
        self._clock = clock
        self._steps = 0
        self._t0_s = 0.0 if self.lockstep else clock()
        self._node = node
        if jitter_s is None:
            jitter_s = 0.0 if self.lockstep else 0.5 * self.period_s
        self.supervision = Supervision(self.period_s, timeout_periods, max_age_periods, jitter_s)
        self._rx = E2EReceiver(self.supervision, self._now_s())
        self._tx_counter = 0
        self._sent_this_period = False
        self._user_enabled = True
        self._latched = False
        self._bus_faults = FaultFlag.NONE
        self._reset_pending_since_s: float | None = None
        self._command_v = 0.0
        self._status: Status | None = None
        self._status_t_s = math.nan
        self._applied_v = 0.0
        self.last_error: str | None = None
        self._closed = False
        self.frames_received = 0
        self.frames_rejected = 0
        if connect_timeout_s > 0:
            self._wait_first_status(connect_timeout_s)
        self._poll()

    # --- driver interface ----------------------------------------------------------
    @property
    def enabled(self) -> bool:
        return self._user_enabled and not self._latched

    @property
    def fault_latched(self) -> bool:
        """True while a bus fault holds the driver in the safe state."""
        return self._latched

    @property
    def bus_faults(self) -> FaultFlag:
        """The latched bus fault bits (``NONE`` when not latched)."""
        return self._bus_faults

    def enable(self) -> None:
        """Allow motor commands again (a latched bus fault needs :meth:`reset_fault`)."""
        self._user_enabled = True

    def disable(self) -> None:
        self._user_enabled = False
        self._command_v = 0.0
        self._send(enable=False, voltage_v=0.0)

    def write(self, voltage_v: float) -> float:
        if not self._user_enabled:
            raise DriverDisabledError("motor is disabled (safe state); enable() first")
        v = float(voltage_v)
        if v != v:
            raise ValueError("voltage_v is NaN")
        limit = self._limit_v()
        v = round(max(-limit, min(limit, v)), 3)
        self._command_v = v
        if self._latched:
            self._send(enable=False, voltage_v=0.0)
            return 0.0
        self._send(enable=True, voltage_v=v)
        return v

    def read(self) -> Sample:
        self._poll()
        return self._sample()

    def step(self) -> None:
        """Lockstep: send this period's command if ``write()`` did not, step the attached
        node, advance one period and take in its status. Real time: only take in frames."""
        if self.lockstep:
            if not self._sent_this_period:
                self._send(enable=self.enabled, voltage_v=self._command_v if self.enabled else 0.0)
            if self._node is not None:
                self._node.step()
            self._steps += 1
            self._sent_this_period = False
        self._poll()

    def reset_fault(self) -> None:
        """Clear a latched bus fault, here and (with ``FaultReset``) in the bench box."""
        now = self._now_s()
        self._latched = False
        self._bus_faults = FaultFlag.NONE
        self._rx.reset(now)
        self._reset_pending_since_s = now
        self.last_error = None

    def close(self) -> None:
        """Send the safe command, close the attached node and (if opened here) the bus."""
        if self._closed:
            return
        self.disable()
        self._closed = True
        if self._node is not None:
            self._node.close()
        if self._owns_bus:
            self.bus.shutdown()

    # --- internals -----------------------------------------------------------------
    def _now_s(self) -> float:
        if self.lockstep:
            return self._steps * self.period_s
        return self._clock() - self._t0_s

    def _limit_v(self) -> float:
        limit = min(self.unit.voltage_limit_v, COMMAND_LIMIT_V)
        if self._status is not None and self._status.supply_v > 0:
            limit = min(limit, self._status.supply_v)
        return limit

    def _latch(self, flags: FaultFlag, why: str) -> None:
        self._latched = True
        self._bus_faults |= flags
        self.last_error = why

    def _send(self, *, enable: bool, voltage_v: float) -> None:
        enable = enable and not self._latched
        command = Command(
            alive_counter=self._tx_counter,
            motor_enable=enable,
            motor_voltage_v=voltage_v if enable else 0.0,
            fault_reset=self._reset_pending_since_s is not None,
        )
        try:
            data = self.codec.encode_command(command)
            msg = can.Message(
                arbitration_id=self.codec.command_id,
                data=data,
                is_extended_id=False,
                timestamp=self._now_s(),
            )
            self.bus.send(msg, timeout=0.0)
        except (can.CanError, CodecError, OSError) as exc:
            self._latch(FaultFlag.BUS_TIMEOUT, f"command not sent: {exc}")
            return
        self._tx_counter = (self._tx_counter + 1) % 16
        self._sent_this_period = True

    def _poll(self) -> None:
        """Drain the receive queue, check every status frame, then the timeout."""
        now = self._now_s()
        while True:
            try:
                msg = self.bus.recv(timeout=0.0)
            except (can.CanError, OSError) as exc:
                self._latch(FaultFlag.BUS_TIMEOUT, f"receive failed: {exc}")
                break
            if msg is None:
                break
            if msg.arbitration_id != self.codec.status_id or msg.is_error_frame:
                continue
            if msg.is_remote_frame:
                continue
            self._take(msg, now)
        if not self._latched and self._rx.timed_out(now):
            self._latch(FaultFlag.BUS_TIMEOUT, "no valid status frame for 3 periods")
        pending = self._reset_pending_since_s
        if pending is not None and now - pending >= self.supervision.timeout_s:
            if self._status is not None and self._status.box_fault is not BoxFault.NONE:
                self._latch(self._status.box_fault.flag, "bench box kept its bus fault")
            self._reset_pending_since_s = None

    def _take(self, msg: can.Message, now: float) -> None:
        self.frames_received += 1
        try:
            status, crc_ok = self.codec.decode_status(msg.data)
        except CodecError:
            status, crc_ok = None, False
        verdict = self._rx.check(
            crc_ok, status.alive_counter if status else -1, float(msg.timestamp), now
        )
        if status is None or verdict is not BoxFault.NONE:
            self.frames_rejected += 1
            self._latch(verdict.flag or FaultFlag.BUS_CRC, f"status frame rejected: {verdict.name}")
            return
        self._status = status
        self._status_t_s = now
        self._applied_v = self._command_v if status.motor_enabled else 0.0
        if status.box_fault is BoxFault.NONE:
            self._reset_pending_since_s = None
        elif self._reset_pending_since_s is None:
            self._latch(status.box_fault.flag, f"bench box bus fault: {status.box_fault.name}")

    def _sample(self) -> Sample:
        s = self._status
        faults = self._bus_faults if self._latched else FaultFlag.NONE
        if not self.enabled:
            faults |= FaultFlag.DRIVER_DISABLED
        u = self.unit
        if s is None:
            nan = math.nan
            return Sample(self._now_s(), nan, nan, nan, nan, nan, nan, 0.0, faults)
        v1 = u.adc_min_v + s.sensor1_raw * u.adc_lsb_v
        v2 = u.adc_min_v + s.sensor2_raw * u.adc_lsb_v
        return Sample(
            t_s=self._status_t_s,
            sensor1_v=v1,
            sensor2_v=v2,
            sensor1_deg=u.sensor1_deg_from_v(v1),
            sensor2_deg=u.sensor2_deg_from_v(v2),
            current_a=s.motor_current_a,
            supply_v=s.supply_v,
            applied_v=self._applied_v if self.enabled else 0.0,
            faults=faults | (s.unit_faults & STATUS_FAULTS),
        )

    def _wait_first_status(self, timeout_s: float) -> None:
        deadline = time.monotonic() + timeout_s
        while True:
            remaining = deadline - time.monotonic()
            if remaining <= 0:
                raise NotConnectedError(
                    f"no ThrottleStatus frame (id 0x{self.codec.status_id:X}) within "
                    f"connect_timeout_s={timeout_s}"
                )
            msg = self.bus.recv(timeout=remaining)
            if msg is not None and msg.arbitration_id == self.codec.status_id:
                self._take(msg, self._now_s())
                return
