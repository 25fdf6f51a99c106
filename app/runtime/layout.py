"""The shared-memory segment of one unit: header (health + control words), histogram, ring.

Layout (little-endian, 8-byte aligned)::

    [ header: HEADER_SLOTS x int64 ][ lateness histogram: HIST_BINS x int64 ]
    [ stall table: STALL_SLOTS x STALL_WORDS x int64 ][ ring: capacity x RECORD_DTYPE ]

The app process creates and owns the segment (it survives worker restarts); the worker
attaches by name. The worker writes record ``seq`` into slot ``seq % capacity`` and then
publishes ``header[HEAD] = seq + 1``; readers check the head again after copying to drop
records the writer may have overwritten meanwhile (see :mod:`app.runtime.reader`).
The app writes the header when it creates the segment (magic, capacity, record size)
and before each worker start (force-disable cleared, state idle); while a worker runs it
writes only ``header[FORCE_DISABLE]`` (the watchdog's safe state).
"""

from __future__ import annotations

import struct
from multiprocessing import shared_memory

import numpy as np

#: one telemetry sample; packed with :data:`RECORD_STRUCT` in the same order
RECORD_DTYPE = np.dtype(
    [
        ("seq", "<i8"),  # ring sequence number (contiguous; gaps show lost records)
        ("tick", "<i8"),  # loop tick index since the worker started
        ("t_s", "<f8"),  # driver sample time [s]
        ("reference_deg", "<f8"),  # NaN when no reference is active
        ("sensor1_deg", "<f8"),
        ("sensor2_deg", "<f8"),
        ("voltage_v", "<f8"),  # commanded (law output, experiment sample or setpoint)
        ("applied_v", "<f8"),  # what the driver says it applies (after limits)
        ("compensated_v", "<f8"),  # law telemetry[0]; NaN if none
        ("current_a", "<f8"),
        ("b_u_v", "<f8"),  # estimates from the law's telemetry; NaN if none
        ("b_l_v", "<f8"),
        ("dzpos_deg", "<f8"),
        ("region", "<i4"),  # law telemetry[1]; -1 if none
        ("driver_faults", "<u4"),  # hardware.FaultFlag bits of the sample
        ("runtime_faults", "<u4"),  # app.runtime.RuntimeFault latched bits
        ("mode", "<i4"),  # app.runtime.Mode
    ]
)
RECORD_STRUCT = struct.Struct("<qqdddddddddddiIIi")
assert RECORD_STRUCT.size == RECORD_DTYPE.itemsize
#: the ring's bookkeeping fields, which a saved trace replaces by its own time axis
BOOKKEEPING_FIELDS = ("seq", "tick", "t_s")


def trace_channels(*leave_out: str) -> tuple[str, ...]:
    """The record's fields a trace saves, in record order: all but the bookkeeping and
    ``leave_out``."""
    skip = (*BOOKKEEPING_FIELDS, *leave_out)
    return tuple(name for name in RECORD_DTYPE.names or () if name not in skip)


HEADER_SLOTS = 64
HIST_BINS = 10_001  # 1 µs bins 0..9999 µs, last bin: >= 10 ms
HIST_BIN_NS = 1_000
MAGIC = 0x54484C5254  # "THLRT"

# header slot indices (int64 each)
(
    H_MAGIC,
    H_CAPACITY,
    H_RECORD_SIZE,
    H_HEAD,  # next sequence number to be written (= records written so far)
    H_HEARTBEAT,  # +1 every tick
    H_TICKS,
    H_GENERATION,  # +1 every worker start
    H_PID,
    H_PACING,  # 0 lockstep, 1 realtime
    H_PERIOD_NS,
    H_OVERRUNS,  # missed deadlines (skipped slots) since the worker started
    H_OVERRUN_RUN,  # current run of consecutive missed deadlines
    H_LONGEST_RUN,
    H_LATE_MAX_NS,
    H_LATE_LAST_NS,
    H_COMPUTE_LAST_NS,
    H_COMPUTE_MAX_NS,
    H_MODE,
    H_FAULTS,  # latched RuntimeFault bits
    H_DRIVER_FAULTS,  # FaultFlag bits of the last sample
    H_FORCE_DISABLE,  # written by the app's watchdog: 1 = motor off now
    H_GRANTED,  # Granted bits
    H_DECIMATION,
    H_STATE,  # 0 idle/created, 1 running, 2 stopped cleanly
    H_WATCHDOG_TRIPS,
) = range(25)

# the level-2 supervisor's words (core.safety): bits assumed in the last tick (not yet
# confirmed), the tick of the first confirmation since the last reset (-1: none), and the
# limp-home self-test of the current worker (0 not run, 1 passed, 2 failed; its time in µs)
H_SAFETY_ASSUMED = 25
H_SAFETY_FIRST_TICK = 26
H_SELF_TEST = 27
H_SELF_TEST_US = 28
# stalls (ticks woken more than the stall threshold late) recorded in the stall table
# since the worker started, and garbage collections seen by the worker's gc callback
H_STALLS = 29
H_GC_RUNS = 30

#: the stall table (see :mod:`app.runtime.stalls`): the last STALL_SLOTS stalls, stall
#: number n in slot n % STALL_SLOTS, STALL_WORDS int64 words each
STALL_SLOTS = 128
STALL_WORDS = 16

STATE_IDLE, STATE_RUNNING, STATE_STOPPED = 0, 1, 2


_HIST_OFFSET = 8 * HEADER_SLOTS
_STALL_OFFSET = _HIST_OFFSET + 8 * HIST_BINS
_RING_OFFSET = _STALL_OFFSET + 8 * STALL_SLOTS * STALL_WORDS


def segment_size(capacity: int) -> int:
    """Bytes needed for a segment holding ``capacity`` ring records."""
    return _RING_OFFSET + capacity * RECORD_DTYPE.itemsize


class TelemetrySegment:
    """Views on one unit's shared memory (both the app and the worker side).

    ``header``, ``hist``, ``stalls`` and ``ring`` are numpy views for readers;
    ``header_mv``, ``hist_mv``, ``stalls_mv`` (int64 memoryviews) and ``ring_buf``
    (bytes) are the cheap scalar access the worker's hot path uses.
    """

    def __init__(self, shm: shared_memory.SharedMemory, *, owner: bool) -> None:
        self.shm = shm
        self.owner = owner
        buf = shm.buf
        if buf is None:
            raise ValueError(f"shared memory {shm.name!r} is closed")
        h_end, hist_end, stall_end = _HIST_OFFSET, _STALL_OFFSET, _RING_OFFSET
        self.header = np.ndarray((HEADER_SLOTS,), dtype="<i8", buffer=buf, offset=0)
        if owner:
            capacity = (shm.size - stall_end) // RECORD_DTYPE.itemsize
        else:
            if int(self.header[H_MAGIC]) != MAGIC:
                raise ValueError(f"shared memory {shm.name!r} is not a telemetry segment")
            capacity = int(self.header[H_CAPACITY])
        self.capacity = int(capacity)
        self.hist = np.ndarray((HIST_BINS,), dtype="<i8", buffer=buf, offset=h_end)
        self.stalls = np.ndarray(
            (STALL_SLOTS, STALL_WORDS), dtype="<i8", buffer=buf, offset=hist_end
        )
        self.ring = np.ndarray((self.capacity,), dtype=RECORD_DTYPE, buffer=buf, offset=stall_end)
        self.header_mv = buf[:h_end].cast("q")
        self.hist_mv = buf[h_end:hist_end].cast("q")
        self.stalls_mv = buf[hist_end:stall_end].cast("q")
        self.ring_buf = buf[stall_end : stall_end + self.capacity * RECORD_DTYPE.itemsize]
        self.ring_q = self.ring_buf.cast("q")  # the ring as int64 words (seq stores)

    @classmethod
    def create(cls, capacity: int) -> TelemetrySegment:
        """A new zeroed segment for ``capacity`` records (the app side owns it)."""
        if capacity < 16:
            raise ValueError(f"capacity must be >= 16, got {capacity}")
        shm = shared_memory.SharedMemory(create=True, size=segment_size(capacity))
        seg = cls(shm, owner=True)
        seg.header[:] = 0
        seg.hist[:] = 0
        seg.stalls[:] = 0
        seg.header[H_CAPACITY] = seg.capacity
        seg.header[H_RECORD_SIZE] = RECORD_DTYPE.itemsize
        seg.header[H_MAGIC] = MAGIC
        return seg

    @classmethod
    def attach(cls, name: str) -> TelemetrySegment:
        """Attach to an existing segment by name (the worker side)."""
        return cls(shared_memory.SharedMemory(name=name), owner=False)

    @property
    def name(self) -> str:
        return self.shm.name

    def close(self) -> None:
        """Drop the views and close the mapping; the owner also unlinks it."""
        for attr in ("header_mv", "hist_mv", "stalls_mv", "ring_q", "ring_buf"):
            mv = self.__dict__.pop(attr, None)
            if mv is not None:
                mv.release()
        for attr in ("header", "hist", "stalls", "ring"):
            self.__dict__.pop(attr, None)
        try:
            self.shm.close()
        except BufferError:  # a reader still holds a view; the mapping dies with it
            pass
        if self.owner:
            try:
                self.shm.unlink()
            except FileNotFoundError:
                pass
