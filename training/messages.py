"""How error messages quote what the user gave: short, so that a huge input never makes a
huge message."""

from __future__ import annotations

QUOTE_LIMIT = 60


def quoted(value: object, limit: int = QUOTE_LIMIT) -> str:
    """``repr`` of ``value`` for an error message; a longer text is cut to its first
    ``limit`` characters, marked with an ellipsis and its full length."""
    text = value if isinstance(value, str) else repr(value)
    if len(text) <= limit:
        return repr(text) if isinstance(value, str) else text
    head = repr(text[:limit]) if isinstance(value, str) else text[:limit]
    return f"{head}… ({len(text)} characters)"
