"""The simulated bench box: a CAN node that wraps :class:`~hardware.simulated.SimulatedThrottle`.

On each ``step()`` (one 1 ms sample) the box takes in the command frames received since
the last step and checks each (CRC, counter step, freshness, see
:mod:`hardware.can.e2e`); it applies the latest valid command to the simulated unit,
steps the unit one sample and sends a status frame with the new sample. It holds the
last valid command while frames are missing, and switches the motor off by itself (its
own safe state, reported as ``BoxFault``) when commands stop for 3 periods or arrive
corrupted; the fault stays latched until a valid command with ``FaultReset = 1``.

``command_latency_periods`` delays the application of commands by whole samples: 0 is
a box that updates its PWM as a command arrives (the ECU's loop runs on the box's status
frames, as the thesis' AD/DA loop did), 1 is a box that applies commands at its next
own tick.
"""

from __future__ import annotations

from collections import deque

import can

from core.plant import UnitParams
from hardware.base import FaultFlag, Sample
from hardware.can.codec import STATUS_FAULTS, BoxFault, CodecError, Command, Status, ThrottleCodec
from hardware.can.driver import CanBus
from hardware.can.e2e import E2EReceiver, Supervision
from hardware.simulated import SimulatedThrottle

_SAFE = Command(alive_counter=0, motor_enable=False, motor_voltage_v=0.0)


class SimulatedBenchBox:
    """A bench I/O box with a simulated throttle behind it, on a CAN bus.

    Parameters
    ----------
    bus : the box's own bus handle
    unit : a :class:`SimulatedThrottle` to wrap, or a unit (address) to simulate
    seed, temperature_c : passed to :class:`SimulatedThrottle` when ``unit`` is not one
    timeout_periods : no valid command for this many periods switches the motor off
    max_age_periods : a command older than this on arrival is late (``None``: no check)
    command_latency_periods : whole samples between receiving and applying a command
    publish : send the status of the initial sample at once
    """

    def __init__(
        self,
        bus: CanBus,
        unit: SimulatedThrottle | UnitParams | str = "nominal",
        *,
        seed: int = 0,
        temperature_c: float = 20.0,
        timeout_periods: int = 3,
        max_age_periods: float | None = 1.0,
        command_latency_periods: int = 0,
        codec: ThrottleCodec | None = None,
        publish: bool = True,
    ) -> None:
        if command_latency_periods < 0:
            raise ValueError(f"command_latency_periods must be >= 0, got {command_latency_periods}")
        self.bus = bus
        self.codec = codec or ThrottleCodec()
        self.period_s = self.codec.period_s
        if isinstance(unit, SimulatedThrottle):
            self.sim = unit
        else:
            self.sim = SimulatedThrottle(unit, seed=seed, temperature_c=temperature_c)
        self.unit = self.sim.unit
        self.supervision = Supervision(self.period_s, timeout_periods, max_age_periods)
        self._steps = 0
        self._rx = E2EReceiver(self.supervision, 0.0)
        self._tx_counter = 0
        self.box_fault = BoxFault.NONE
        self._command = _SAFE
        self._pipeline: deque[Command] = deque([_SAFE] * command_latency_periods)
        self.last_sample: Sample | None = None
        self.frames_received = 0
        self.frames_rejected = 0
        self.sim.disable()
        if publish:
            self.publish()

    @property
    def t_s(self) -> float:
        return self._steps * self.period_s

    @property
    def safe(self) -> bool:
        """True while the box holds the motor off because of a bus fault."""
        return self.box_fault is not BoxFault.NONE

    @property
    def motor_enabled(self) -> bool:
        return self.sim.enabled

    def step(self) -> None:
        """Receive, check, apply, simulate one sample, send the status."""
        now = self.t_s
        self._receive(now)
        if not self.safe and self._rx.timed_out(now):
            self.box_fault = BoxFault.TIMEOUT
        command = _SAFE if self.safe else self._command
        self._pipeline.append(command)
        applied = self._pipeline.popleft()
        if self.safe or not applied.motor_enable:
            self.sim.disable()
        else:
            self.sim.enable()
            self.sim.write(applied.motor_voltage_v)
        self.sim.step()
        self._steps += 1
        self.publish()

    def publish(self) -> None:
        """Read the unit's current sample and send it as a status frame."""
        sample = self.sim.read()
        self.last_sample = sample
        u = self.unit
        top = (1 << u.adc_bits) - 1
        status = Status(
            alive_counter=self._tx_counter,
            sensor1_raw=_counts(sample.sensor1_v, u.adc_min_v, u.adc_lsb_v, top),
            sensor2_raw=_counts(sample.sensor2_v, u.adc_min_v, u.adc_lsb_v, top),
            motor_current_a=max(-8.192, min(8.19, sample.current_a)),
            supply_v=max(0.0, min(25.5, sample.supply_v)),
            unit_faults=(sample.faults & STATUS_FAULTS) | FaultFlag.NONE,
            box_fault=self.box_fault,
            motor_enabled=self.sim.enabled,
        )
        msg = can.Message(
            arbitration_id=self.codec.status_id,
            data=self.codec.encode_status(status),
            is_extended_id=False,
            timestamp=self.t_s,
        )
        self.bus.send(msg)
        self._tx_counter = (self._tx_counter + 1) % 16

    def close(self) -> None:
        self.sim.disable()
        self.bus.shutdown()

    def _receive(self, now: float) -> None:
        while True:
            msg = self.bus.recv(timeout=0.0)
            if msg is None:
                return
            if msg.arbitration_id != self.codec.command_id or msg.is_error_frame:
                continue
            self.frames_received += 1
            try:
                command, crc_ok = self.codec.decode_command(msg.data)
            except CodecError:
                command, crc_ok = _SAFE, False
            verdict = self._rx.check(crc_ok, command.alive_counter, float(msg.timestamp), now)
            if self.safe:
                # latched: only a CRC-valid, fresh reset request clears the fault
                if crc_ok and command.fault_reset and verdict is not BoxFault.TIMEOUT:
                    self.box_fault = BoxFault.NONE
                    self._rx.reset(now)
                    self._rx.check(True, command.alive_counter, float(msg.timestamp), now)
                    self._command = command
                continue
            if verdict is BoxFault.NONE:
                self._command = command
            else:
                self.frames_rejected += 1
                self.box_fault = verdict
                self._command = _SAFE


def _counts(volts: float, adc_min_v: float, lsb_v: float, top: int) -> int:
    return max(0, min(top, round((volts - adc_min_v) / lsb_v)))
