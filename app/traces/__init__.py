"""Run traces: MDF4 files (asammdf) in the data directory, CSV export on request.

A :class:`Trace` is a time base ``t_s`` and named channels of equal length; a channel's
unit comes from its name's suffix (``sensor1_deg`` → ``deg``, ``voltage_v`` → ``V``; see
:func:`unit_of`). Jobs write a run's trace once with :func:`write_mdf4`; downloads read
it back with :func:`read_mdf4` and, for CSV, :func:`to_csv` (one header row of channel
names, ``t_s`` first, one row per sample, empty cells for NaN).
"""

from __future__ import annotations

import io
import math
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

SUFFIX_UNITS = (
    ("_deg", "deg"),
    ("_v", "V"),
    ("_a", "A"),
    ("_s", "s"),
    ("_pct", "%"),
    ("_c", "degC"),
)


class TraceError(ValueError):
    """A trace whose channels do not fit its time base, or an unreadable trace file."""


def unit_of(name: str) -> str:
    """The physical unit a channel name carries (``""`` for counters and flags)."""
    for suffix, unit in SUFFIX_UNITS:
        if name.endswith(suffix):
            return unit
    return ""


@dataclass(frozen=True)
class Trace:
    """Samples on one time base: ``t_s`` shape (n,), each channel shape (n,)."""

    t_s: np.ndarray
    channels: dict[str, np.ndarray] = field(default_factory=dict)
    comment: str = ""

    def __post_init__(self) -> None:
        n = self.t_s.shape[0] if self.t_s.ndim == 1 else -1
        if n < 0:
            raise TraceError(f"t_s must be one-dimensional, got shape {self.t_s.shape}")
        if n > 1 and not np.all(np.diff(self.t_s) > 0):
            raise TraceError("t_s must increase strictly")
        for name, values in self.channels.items():
            if values.shape != (n,):
                raise TraceError(f"channel {name!r} has shape {values.shape}, expected ({n},)")

    @property
    def n_samples(self) -> int:
        return int(self.t_s.shape[0])


def write_mdf4(path: Path, trace: Trace) -> Path:
    """Write ``trace`` as an MDF 4.10 file (one channel group, units from the names)."""
    from asammdf import MDF, Signal

    mdf = MDF(version="4.10")
    signals = [
        Signal(
            samples=np.ascontiguousarray(values),
            timestamps=np.ascontiguousarray(trace.t_s, dtype=np.float64),
            name=name,
            unit=unit_of(name),
        )
        for name, values in trace.channels.items()
    ]
    if signals:
        mdf.append(signals, comment=trace.comment or "throttlelab trace")
    path.parent.mkdir(parents=True, exist_ok=True)
    mdf.save(path, overwrite=True)
    mdf.close()
    return path


def read_mdf4(path: Path) -> Trace:
    """Read a trace written by :func:`write_mdf4` (channel order kept)."""
    from asammdf import MDF

    if not path.is_file():
        raise TraceError(f"trace file {str(path)!r} does not exist")
    with MDF(path) as mdf:
        names = [
            ch.name for group in mdf.groups for ch in group.channels if ch.name not in ("time", "t")
        ]
        channels: dict[str, np.ndarray] = {}
        t_s = np.empty(0)
        for name in names:
            sig = mdf.get(name)
            channels[name] = np.asarray(sig.samples)
            t_s = np.asarray(sig.timestamps, dtype=np.float64)
    return Trace(t_s=t_s, channels=channels)


def _cell(value: object) -> str:
    if isinstance(value, float):
        return "" if not math.isfinite(value) else repr(value)
    return str(value)


def to_csv(trace: Trace) -> str:
    """The trace as CSV text: header ``t_s,<channels…>``, floats in full precision."""
    out = io.StringIO()
    names = list(trace.channels)
    out.write(",".join(["t_s", *names]) + "\n")
    columns = [trace.t_s.tolist(), *(trace.channels[n].tolist() for n in names)]
    for row in zip(*columns, strict=True):
        out.write(",".join(_cell(v) for v in row) + "\n")
    return out.getvalue()
