"""Bus faults to inject (SPEC §4): a wrapper around one node's bus handle that drops,
corrupts, delays or re-counts the frames that node sends.

Frames are numbered in the order the node sends them (0, 1, ...); in lockstep each node
sends one frame per period, so a frame number is a period number. Delayed frames keep
their original timestamp, so the receiver sees them late.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import can

from hardware.can.codec import ThrottleCodec
from hardware.can.driver import CanBus


@dataclass
class FaultPlan:
    """What to do to which sent frames (frame numbers as sent through the wrapper).

    Attributes
    ----------
    drop : frames that never reach the bus
    corrupt : frames with one data bit flipped (the CRC no longer matches)
    counter_jump : frames whose alive counter is advanced by this much, CRC recomputed
    delay : frames held back and sent after this many later frames
    delay_from : ``(first, periods)``: every frame from ``first`` on held ``periods`` frames
    stop_after : frames from this number on are never sent (a stopped sender)
    """

    drop: set[int] = field(default_factory=set)
    corrupt: set[int] = field(default_factory=set)
    counter_jump: dict[int, int] = field(default_factory=dict)
    delay: dict[int, int] = field(default_factory=dict)
    delay_from: tuple[int, int] | None = None
    stop_after: int | None = None


class FaultyBus:
    """A bus handle that applies a :class:`FaultPlan` to the frames sent through it."""

    def __init__(
        self, bus: CanBus, plan: FaultPlan | None = None, codec: ThrottleCodec | None = None
    ) -> None:
        self.bus = bus
        self.plan = plan or FaultPlan()
        self.codec = codec or ThrottleCodec()
        self.sent = 0
        self._held: list[tuple[int, can.Message]] = []

    def send(self, msg: can.Message, timeout: float | None = None) -> None:
        index = self.sent
        self.sent += 1
        p = self.plan
        out = msg
        if index in p.corrupt:
            data = bytearray(msg.data)
            data[3] ^= 0x10
            out = _with_data(msg, bytes(data))
        if index in p.counter_jump:
            data = bytearray(out.data)
            data[1] = (data[1] & 0xF0) | ((data[1] + p.counter_jump[index]) & 0x0F)
            out = _with_data(out, self.codec.protect(out.arbitration_id, data))
        hold = p.delay.get(index)
        if p.delay_from is not None and index >= p.delay_from[0]:
            hold = p.delay_from[1]
        stopped = p.stop_after is not None and index >= p.stop_after
        if hold:
            self._held.append((index + hold, out))
        elif not (index in p.drop or stopped):
            self.bus.send(out, timeout)
        due = [m for release, m in self._held if release <= index]
        self._held = [(r, m) for r, m in self._held if r > index]
        for m in due:
            self.bus.send(m, timeout)

    def recv(self, timeout: float | None = None) -> can.Message | None:
        return self.bus.recv(timeout)

    def shutdown(self) -> None:
        self.bus.shutdown()


def _with_data(msg: can.Message, data: bytes) -> can.Message:
    return can.Message(
        timestamp=msg.timestamp,
        arbitration_id=msg.arbitration_id,
        is_extended_id=msg.is_extended_id,
        data=data,
    )
