"""How parameter-set content maps to calibration-tool names, units and kinds.

Every leaf of the content becomes one item named by its path: object keys joined with
``.`` and list-of-object indices as ``[i]`` (e.g. ``dead_zone.b_u_v``,
``controller.above.state_feedback_gain``, ``evidence.battery.steps[3].overshoot_percent``);
ASAP2 identifiers allow ``.`` and ``[]``, so the names go unchanged into DCM and CDF. The
unit is read from the key's suffix (:data:`SUFFIX_UNITS`, longest match; none → ``-``).
Kinds: ``scalar`` (number), ``bool`` (0/1), ``text`` (string), ``vector`` (list of
numbers) and ``matrix`` (rows × columns). Null values, empty lists and empty objects have
no calibration-tool form and are left out (the JSON export keeps them).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

from app.store.content import FIELD_DOCS, array_shape

#: key suffix → engineering unit (longest suffix wins).
SUFFIX_UNITS: dict[str, str] = {
    "_deg_per_v": "deg/V",
    "_v_per_deg": "V/deg",
    "_rad_per_s": "rad/s",
    "_deg_per_s": "deg/s",
    "_percent": "%",
    "_pct_angle": "%angle",
    "_deg": "deg",
    "_rad": "rad",
    "_v": "V",
    "_a": "A",
    "_ohm": "Ohm",
    "_h": "H",
    "_s": "s",
    "_ms": "ms",
    "_us": "us",
    "_hz": "Hz",
    "_degc": "degC",
    "_k": "K",
    "_nm": "Nm",
}


@dataclass(frozen=True)
class Item:
    """One exported value: ``value`` is a float/str/bool, a list, or a list of rows."""

    name: str
    kind: str  # "scalar" | "bool" | "text" | "vector" | "matrix"
    value: Any
    unit: str
    long_name: str


def unit_of(key: str) -> str:
    """The unit implied by a key's suffix, ``-`` when there is none."""
    lowered = key.lower()
    for suffix in sorted(SUFFIX_UNITS, key=len, reverse=True):
        if lowered.endswith(suffix) and len(lowered) > len(suffix):
            return SUFFIX_UNITS[suffix]
    return "-"


def _long_name(path: str) -> str:
    doc = FIELD_DOCS.get(path)
    return doc if doc else path.replace(".", " / ")


def flatten(content: dict[str, Any]) -> list[Item]:
    """The content's leaves as export items, in a stable (sorted-key) order."""
    items: list[Item] = []

    def walk(value: Any, path: str, key: str) -> None:
        if isinstance(value, dict):
            for sub in sorted(value):
                walk(value[sub], f"{path}.{sub}" if path else sub, sub)
            return
        if value is None:
            return
        if isinstance(value, list):
            if not value:
                return
            if all(isinstance(v, dict) for v in value):
                for i, item in enumerate(value):
                    walk(item, f"{path}[{i}]", key)
                return
            if all(isinstance(v, str) for v in value):
                for i, item in enumerate(value):
                    items.append(Item(f"{path}[{i}]", "text", item, "-", _long_name(path)))
                return
            shape = array_shape(value)
            if shape is None:
                raise ValueError(f"{path}: not a vector or matrix")
            kind = "vector" if len(shape) == 1 else "matrix"
            items.append(Item(path, kind, value, unit_of(key), _long_name(path)))
            return
        if isinstance(value, bool):
            items.append(Item(path, "bool", value, "-", _long_name(path)))
        elif isinstance(value, str):
            items.append(Item(path, "text", value, "-", _long_name(path)))
        else:
            items.append(Item(path, "scalar", value, unit_of(key), _long_name(path)))

    walk(content, "", "")
    return items


def format_number(value: float | int) -> str:
    """Shortest text that reads back to the same float (``repr``), ints unchanged."""
    if isinstance(value, bool):
        return "1" if value else "0"
    if isinstance(value, int):
        return str(value)
    return repr(float(value))
