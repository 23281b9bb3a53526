"""Service-level errors; ``server.errors`` maps each to an HTTP status with a JSON body."""

from __future__ import annotations

from training.messages import QUOTE_LIMIT, quoted  # noqa: F401 (re-exported: the CLI's rule)


class ServiceError(Exception):
    """Base: ``status`` is the HTTP status the API answers with; ``str(e)`` the message."""

    status = 500


class NotFound(ServiceError):
    status = 404


class Invalid(ServiceError):
    """Input that passed the schema but cannot be used (wrong latent length for the bundle...)."""

    status = 422


class Conflict(ServiceError):
    status = 409


class Unavailable(ServiceError):
    """A part that is not loaded (no bundle, no GL context, no importance sampling)."""

    status = 503


NO_BUNDLE = "no autoencoder bundle loaded"

MESSAGE_CHARS = 300
"""an error message is cut to this many characters (the net under ``quoted``: messages from
parsers that may quote more of the input)"""


def clip(message: str, limit: int = MESSAGE_CHARS) -> str:
    """``message`` cut to ``limit`` characters and "…"."""
    return message if len(message) <= limit else message[:limit] + "…"
