"""Canonical JSON and content hashes.

The canonical form is ``json.dumps`` with sorted keys, no whitespace, UTF-8 and no NaN or
infinity; the content hash is the hex sha256 of it. Both backends store JSON so that the
canonical form survives a round trip (integers stay integers, floats keep their value).
"""

from __future__ import annotations

import hashlib
import json
from typing import Any


def canonical_json(value: Any) -> str:
    """The canonical JSON text of ``value`` (sorted keys, compact, NaN refused)."""
    return json.dumps(
        value, sort_keys=True, separators=(",", ":"), ensure_ascii=False, allow_nan=False
    )


def sha256_hex(text: str) -> str:
    """Hex sha256 of the UTF-8 bytes of ``text``."""
    return hashlib.sha256(text.encode("utf-8")).hexdigest()


def content_hash(content: Any) -> str:
    """The content hash of a parameter set: sha256 of its canonical JSON."""
    return sha256_hex(canonical_json(content))
