"""Domain errors of the store's services.

Each carries ``http_status``, the answer a REST route should give, so routes map them
without a table of their own: ``except StoreError as e: raise HTTPException(e.http_status,
str(e))``. Messages name the offending id, field or state.
"""

from __future__ import annotations


class StoreError(Exception):
    """Base class of every error the services raise on purpose."""

    http_status = 400


class NotFound(StoreError, LookupError):
    """An id or name that does not exist."""

    http_status = 404


class Conflict(StoreError):
    """The request collides with the current state (a duplicate, a concurrent change)."""

    http_status = 409


class InvalidTransition(Conflict):
    """A status change the life cycle does not allow (e.g. approving a draft)."""


class PreconditionFailed(StoreError):
    """The caller's expected ETag no longer matches the row (optimistic concurrency)."""

    http_status = 412


class PermissionDenied(StoreError):
    """The actor's role does not allow the action, or the action is forbidden to them."""

    http_status = 403


class Unauthenticated(StoreError):
    """Bad credentials: unknown user, wrong password, invalid/expired/revoked token."""

    http_status = 401


class ValidationError(StoreError, ValueError):
    """Bad input; ``field`` is the dotted path of the offending field."""

    http_status = 422

    def __init__(self, field: str, message: str) -> None:
        super().__init__(f"{field}: {message}")
        self.field = field
        self.message = message
