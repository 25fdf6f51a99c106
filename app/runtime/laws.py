"""Laws installed on a running worker: built and warmed up beside the loop, swapped in
between two ticks.

A law's first ticks load its numba-compiled kernels and import what its objects need
(python-control, scipy): hundreds of milliseconds, far beyond one 1 ms period. Done on
the control thread they stall the loop and trip the watchdog. So ``set_law`` hands the
law's spec to a :class:`LawPreparer` thread, which builds the law, ticks it through
:data:`WARM_UP` on a synthetic plate and resets it; the control thread only takes the
finished law from a queue (:meth:`LawPreparer.finished`) and installs it.

The preparer thread is started before the control thread takes SCHED_FIFO and its CPU
(threads inherit both). For each law it takes the control thread's CPU at one SCHED_FIFO
priority below it (:class:`Scheduling`): it then runs only while the control thread
sleeps, and when the control thread wakes wanting the GIL the preparer is on the CPU to
hand it over at once. As an ordinary thread it could be preempted by any other process
while holding the GIL, and the loop would wait for it (a priority inversion).

A law's kernels still load on first use; the worker warms one law of each kind at
start-up (``RuntimeConfig.warm_laws``), so the preparer's ticks run code already loaded.
"""

from __future__ import annotations

import contextlib
import os
import pickle
import queue
import threading
from dataclasses import dataclass
from typing import Any

from app.runtime.loop import build_law
from app.runtime.protocol import ControlLaw, LawSpec

#: the factory that installs a law built elsewhere (see :func:`installed_law`)
INSTALLED_FACTORY = "app.runtime.laws:installed_law"

#: references [deg from the dead-zone] and angles the warm-up ticks through, so that
#: every compiled path of a law (above, below with positioning, a crossing) is loaded
#: before the loop's first closed-loop tick rather than in it
WARM_UP = ((5.0, 4.0), (-5.0, -4.9), (-5.0, -5.0), (3.0, -5.0), (3.0, 3.0))
WARM_UP_TICKS = 60
#: the armature current the warm-up feeds a current-measuring law [A]
WARM_UP_CURRENT_A = 0.2


def warm_up(law: Any, dead_zone_deg: float) -> None:
    """Tick the law through :data:`WARM_UP` on a synthetic plate, then reset it."""
    current = WARM_UP_CURRENT_A if getattr(law, "measures_current", False) else None
    law.reset(dead_zone_deg)
    for reference, angle in WARM_UP:
        for _ in range(WARM_UP_TICKS):
            law.update(dead_zone_deg + angle, dead_zone_deg + reference, current)
    law.reset(dead_zone_deg)


def law_dead_zone_deg(law: Any) -> float | None:
    """The law's own dead-zone position estimate [deg], if it has one."""
    dead_zone = getattr(law, "dead_zone", None)
    position = getattr(dead_zone, "dzpos_deg", None)
    return None if position is None else float(position)


def prepare_law(spec: LawSpec) -> ControlLaw:
    """Build the law and warm it up at its dead-zone (laws without one are not ticked)."""
    law = build_law(spec)
    position = law_dead_zone_deg(law)
    if position is not None:
        warm_up(law, position)
    return law


def installed_law(law_pickle: bytes) -> Any:
    """Worker factory for a law built in the app process and sent pickled.

    The bytes are unpickled here, on the preparer thread: unpickling imports the
    modules of the law's objects, which must not happen on the control thread.
    """
    return pickle.loads(law_pickle)


@dataclass(frozen=True)
class Scheduling:
    """A thread's CPUs and SCHED_FIFO priority (None: not a realtime thread)."""

    cpus: frozenset[int] | None
    fifo_priority: int | None

    @classmethod
    def of_this_thread(cls) -> Scheduling:
        cpus = frozenset(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else None
        priority = None
        if hasattr(os, "sched_getscheduler") and os.sched_getscheduler(0) == os.SCHED_FIFO:
            priority = os.sched_getparam(0).sched_priority
        return cls(cpus, priority)

    def below(self) -> Scheduling:
        """Where a helper of a thread with this scheduling runs: its CPUs, one FIFO
        priority lower (an ordinary thread when there is no lower FIFO priority)."""
        priority = self.fifo_priority
        return Scheduling(self.cpus, priority - 1 if priority and priority > 1 else None)

    def apply(self) -> None:
        """Give the calling thread this scheduling (what the OS refuses is left as is)."""
        with contextlib.suppress(OSError, AttributeError):
            if self.cpus:
                os.sched_setaffinity(0, self.cpus)
        with contextlib.suppress(OSError, AttributeError):
            if self.fifo_priority is None:
                os.sched_setscheduler(0, os.SCHED_OTHER, os.sched_param(0))
            else:
                os.sched_setscheduler(0, os.SCHED_FIFO, os.sched_param(self.fifo_priority))


@dataclass(frozen=True)
class PreparedLaw:
    """A finished preparation: the law, or why it could not be built."""

    rid: int
    factory: str
    law: ControlLaw | None
    error: str | None


class LawPreparer:
    """A daemon thread that prepares one law at a time (see the module docstring)."""

    def __init__(self) -> None:
        self._todo: queue.SimpleQueue[tuple[int, LawSpec, Scheduling] | None] = queue.SimpleQueue()
        self._done: queue.SimpleQueue[PreparedLaw] = queue.SimpleQueue()
        self.pending: int | None = None
        self._thread = threading.Thread(target=self._run, name="law-preparer", daemon=True)
        self._thread.start()

    def submit(self, rid: int, spec: LawSpec) -> None:
        """Start preparing ``spec`` for the command ``rid`` (one at a time); call it on
        the control thread (the preparer runs just below its scheduling)."""
        if self.pending is not None:
            raise RuntimeError("another law is still being prepared")
        self.pending = rid
        self._todo.put((rid, spec, Scheduling.of_this_thread().below()))

    def finished(self) -> PreparedLaw | None:
        """The finished preparation, if there is one (never waits)."""
        if self._done.empty():
            return None  # every tick asks: no queue.Empty raised for the common answer
        try:
            done = self._done.get_nowait()
        except queue.Empty:
            return None
        self.pending = None
        return done

    def close(self) -> None:
        self._todo.put(None)

    def _run(self) -> None:
        idle = Scheduling.of_this_thread()
        while (job := self._todo.get()) is not None:
            rid, spec, scheduling = job
            scheduling.apply()
            try:
                law = prepare_law(spec)
            except Exception as exc:
                error = f"set_law: {type(exc).__name__}: {exc}"
                self._done.put(PreparedLaw(rid, spec.factory, None, error))
            else:
                self._done.put(PreparedLaw(rid, spec.factory, law, None))
            finally:
                idle.apply()
