"""REST routes, one module per resource; each module exports ``router``."""

from typing import Annotated

from fastapi import Path

MAX_ID = 2**63 - 1

#: A database id in a path: a positive 64-bit integer (else 422 naming the parameter).
Id = Annotated[int, Path(ge=1, le=MAX_ID)]
