"""Parameter-set exports: lossless JSON (re-importable), DCM and ASAM CDF 2.0 XML.

Each exporter takes a :class:`SetIdentity` (``identity_of(parameter_set)``) and the content::

    text = export_dcm(identity_of(ps), ps.content)

Names, units and kinds of the exported items are described in :mod:`app.exports.naming`.
"""

from app.exports.cdf import export_cdf
from app.exports.dcm import export_dcm
from app.exports.identity import SetIdentity, identity_of
from app.exports.json_export import ImportedSet, export_json, import_json
from app.exports.naming import Item, flatten, unit_of

FORMATS = {
    "json": ("application/json", ".json"),
    "dcm": ("text/plain; charset=utf-8", ".dcm"),
    "cdf": ("application/xml", ".cdfx"),
}

__all__ = [
    "FORMATS",
    "ImportedSet",
    "Item",
    "SetIdentity",
    "export_cdf",
    "export_dcm",
    "export_json",
    "flatten",
    "identity_of",
    "import_json",
    "unit_of",
]
