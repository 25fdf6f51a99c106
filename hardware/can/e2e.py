"""The receiver checks both ends of the bench bus run on every frame (SPEC §6 "Bus").

A frame is valid when its CRC is right, its alive counter is exactly one more (mod 16)
than the previous frame's, and it is fresh. "Fresh" has two parts: a frame whose
timestamp is more than ``max_age_s`` older than the receiver's clock is late (only when
the bus stamps frames on the receiver's clock, as the lockstep virtual bus does), and two
consecutive valid frames whose timestamps are ``timeout_s`` or more apart mean frames
were lost or late (the device's own clock, so any interface). Independently, no valid
frame for ``timeout_s`` on the receiver's clock is a timeout.

The first frame after :meth:`E2EReceiver.reset` sets the counter reference.
"""

from __future__ import annotations

from dataclasses import dataclass

from hardware.can.codec import COUNTER_MODULO, BoxFault

#: tolerance of the time comparisons [s] (lockstep times are sums of 1 ms steps)
_EPS_S = 1e-9


@dataclass(frozen=True, slots=True)
class Supervision:
    """How strictly a receiver supervises a cyclic frame.

    Attributes
    ----------
    period_s : nominal cycle time of the frame [s]
    timeout_periods : no valid frame for this many periods is a timeout (SPEC: 3)
    max_age_periods : a frame older than this on arrival is late; ``None`` when frame
        timestamps are not on the receiver's clock (real interfaces)
    jitter_s : allowance added to the timeout for a real-time clock [s]
    """

    period_s: float = 1e-3
    timeout_periods: int = 3
    max_age_periods: float | None = None
    jitter_s: float = 0.0

    def __post_init__(self) -> None:
        if not self.period_s > 0:
            raise ValueError(f"period_s must be positive, got {self.period_s}")
        if self.timeout_periods < 1:
            raise ValueError(f"timeout_periods must be >= 1, got {self.timeout_periods}")
        if self.max_age_periods is not None and self.max_age_periods < 0:
            raise ValueError(f"max_age_periods must be >= 0, got {self.max_age_periods}")
        if self.jitter_s < 0:
            raise ValueError(f"jitter_s must be >= 0, got {self.jitter_s}")

    @property
    def timeout_s(self) -> float:
        return self.timeout_periods * self.period_s + self.jitter_s


class E2EReceiver:
    """Counter, CRC and freshness checks of one cyclic frame at one receiver."""

    def __init__(self, supervision: Supervision, now_s: float) -> None:
        self.supervision = supervision
        self._timeout_s = supervision.timeout_s
        self._max_age_s = (
            None
            if supervision.max_age_periods is None
            else supervision.max_age_periods * supervision.period_s
        )
        self.reset(now_s)

    def reset(self, now_s: float) -> None:
        """Forget the counter reference; the timeout counts from ``now_s``."""
        self._last_counter: int | None = None
        self._last_stamp_s: float | None = None
        self.last_valid_s = now_s

    def check(self, crc_ok: bool, counter: int, stamp_s: float, now_s: float) -> BoxFault:
        """Check one frame; ``BoxFault.NONE`` when it is valid.

        The counter reference follows every frame with a good CRC, so one jump is one
        fault and the stream is judged again from the next frame on.
        """
        if not crc_ok:
            return BoxFault.CRC
        last, self._last_counter = self._last_counter, counter
        if last is not None and counter != (last + 1) % COUNTER_MODULO:
            return BoxFault.COUNTER
        if self._max_age_s is not None and now_s - stamp_s > self._max_age_s + _EPS_S:
            return BoxFault.TIMEOUT
        previous, self._last_stamp_s = self._last_stamp_s, stamp_s
        if previous is not None and stamp_s - previous >= self._timeout_s - _EPS_S:
            return BoxFault.TIMEOUT
        self.last_valid_s = now_s
        return BoxFault.NONE

    def timed_out(self, now_s: float) -> bool:
        """True when no valid frame arrived for the timeout."""
        return now_s - self.last_valid_s >= self._timeout_s - _EPS_S
