"""The OpenAPI document with the limits this app's settings set: a value marked
``schemas.SETTING`` (``NBRDF_MAX_RENDER_SIZE`` for render sizes, ``NBRDF_MAX_BATCH`` for
batches) gets that setting as its ``maximum`` (numbers) or ``maxItems`` (arrays), so a request
the schema allows is one the routes take."""

from __future__ import annotations

from typing import Any

from fastapi import FastAPI

from server.api.schemas import SETTING
from server.settings import Settings


def apply_settings(node: Any, settings: Settings) -> None:
    """Replace every ``SETTING`` marker under ``node`` by the bound it names (in place)."""
    if isinstance(node, dict):
        name = node.pop(SETTING, None)
        if name is not None:
            limit = getattr(settings, name)
            key = "maxItems" if node.get("type") == "array" else "maximum"
            node[key] = min(node.get(key, limit), limit)
        for v in node.values():
            apply_settings(v, settings)
    elif isinstance(node, list):
        for v in node:
            apply_settings(v, settings)


def install_openapi(app: FastAPI, settings: Settings) -> None:
    """``app.openapi()`` (cached by FastAPI in ``app.openapi_schema``) with the settings' bounds."""
    build = app.openapi

    def openapi() -> dict[str, Any]:
        if app.openapi_schema is None:
            apply_settings(build(), settings)
        return app.openapi_schema

    app.openapi = openapi  # type: ignore[method-assign]
