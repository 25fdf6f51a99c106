"""The telemetry record has one definition (RECORD_DTYPE): the worker's struct packer
matches it field by field, and the dashboard's TypeScript type is generated from it."""

from __future__ import annotations

import importlib.util
import struct
from pathlib import Path
from types import ModuleType

import numpy as np

from app.runtime.layout import RECORD_DTYPE, RECORD_STRUCT

ROOT = Path(__file__).resolve().parents[3]
COMMITTED_TS = ROOT / "frontend" / "src" / "lib" / "telemetry.record.ts"

#: struct format code → (numpy kind, item size)
_CODES = {"q": ("i", 8), "Q": ("u", 8), "i": ("i", 4), "I": ("u", 4), "d": ("f", 8), "f": ("f", 4)}


def generator() -> ModuleType:
    path = ROOT / "scripts" / "gen_telemetry_ts.py"
    spec = importlib.util.spec_from_file_location("gen_telemetry_ts", path)
    assert spec is not None and spec.loader is not None
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_the_struct_codes_match_the_dtype_field_by_field() -> None:
    fmt = RECORD_STRUCT.format
    assert fmt[0] == "<", "the record is little-endian on every platform"
    codes = fmt[1:]
    names = RECORD_DTYPE.names or ()
    assert len(codes) == len(names), (codes, names)
    offset = 0
    for code, name in zip(codes, names, strict=True):
        field, at = RECORD_DTYPE.fields[name][:2]
        kind, size = _CODES[code]
        assert (field.kind, field.itemsize, field.byteorder in "<=|") == (kind, size, True), name
        assert at == offset, f"{name}: dtype offset {at}, struct offset {offset}"
        offset += struct.calcsize("<" + code)
    assert offset == RECORD_STRUCT.size == RECORD_DTYPE.itemsize


def test_a_packed_record_reads_back_through_the_dtype() -> None:
    names = RECORD_DTYPE.names or ()
    values = []
    for i, name in enumerate(names):
        kind = RECORD_DTYPE.fields[name][0].kind
        values.append(float(i) + 0.25 if kind == "f" else i + 1)
    buf = RECORD_STRUCT.pack(*values)
    record = np.frombuffer(buf, dtype=RECORD_DTYPE)[0]
    assert {n: record[n].item() for n in names} == dict(zip(names, values, strict=True))


def test_the_committed_typescript_is_the_generators_output() -> None:
    assert COMMITTED_TS.read_text() == generator().typescript(), (
        "frontend/src/lib/telemetry.record.ts is stale: run "
        "`.venv/bin/python scripts/gen_telemetry_ts.py > frontend/src/lib/telemetry.record.ts`"
    )


def test_the_typescript_names_every_field_with_its_kind() -> None:
    text = generator().typescript()
    for name in RECORD_DTYPE.names or ():
        kind = RECORD_DTYPE.fields[name][0].kind
        assert f"  {name}: {'number | null' if kind == 'f' else 'number'};" in text


def test_a_trace_saves_every_field_but_the_rings_bookkeeping_in_record_order() -> None:
    from app.jobs.kinds import recording, step

    names = RECORD_DTYPE.names or ()
    assert recording.CHANNELS == names[3:]
    assert names[:3] == ("seq", "tick", "t_s")
    assert step.CHANNELS == tuple(n for n in names[3:] if not n.endswith("_faults"))
