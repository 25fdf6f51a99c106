"""Lossless JSON export and its re-import.

The document is ``{"format": "throttlelab.parameter-set", "format_version": 1,
"identity": {...}, "content": {...}}``; the content is written exactly as stored and its
hash is checked on import, so export → import gives back the same content and hash.
"""

from __future__ import annotations

import json
from dataclasses import dataclass
from typing import Any

from app.exports.identity import SetIdentity
from app.store.canonical import content_hash
from app.store.content import validate_content

FORMAT = "throttlelab.parameter-set"
FORMAT_VERSION = 1


@dataclass(frozen=True)
class ImportedSet:
    """A parsed JSON export: identity as exported, content verified against its hash."""

    identity: SetIdentity
    content: dict[str, Any]


def export_json(identity: SetIdentity, content: dict[str, Any], *, indent: int | None = 2) -> str:
    """The JSON document of one parameter set."""
    document = {
        "format": FORMAT,
        "format_version": FORMAT_VERSION,
        "identity": identity.as_dict(),
        "content": content,
    }
    return (
        json.dumps(document, indent=indent, sort_keys=True, ensure_ascii=False, allow_nan=False)
        + "\n"
    )


def import_json(text: str | bytes) -> ImportedSet:
    """Parse a JSON export; ValueError names the field that is wrong."""
    try:
        document = json.loads(text)
    except json.JSONDecodeError as exc:
        raise ValueError(f"document: not JSON ({exc})") from exc
    if not isinstance(document, dict):
        raise ValueError("document: must be a JSON object")
    if document.get("format") != FORMAT:
        raise ValueError(f"format: expected {FORMAT!r}, got {document.get('format')!r}")
    if document.get("format_version") != FORMAT_VERSION:
        raise ValueError(
            f"format_version: expected {FORMAT_VERSION}, got {document.get('format_version')!r}"
        )
    identity_data = document.get("identity")
    if not isinstance(identity_data, dict):
        raise ValueError("identity: must be an object")
    identity = SetIdentity.from_dict(identity_data)
    content = document.get("content")
    validate_content(content, complete=False)
    assert isinstance(content, dict)
    if content_hash(content) != identity.content_hash:
        raise ValueError("identity.content_hash: does not match the content (altered file?)")
    return ImportedSet(identity=identity, content=content)
