"""A fast path for the hot route, ``GET /api/render`` of a material already in memory (or an
analytic GGX): a pure ASGI middleware that answers it without FastAPI's routing, dependency
solving and query validation (in a py-spy profile of the warm 256 px benchmark, with only the
GIL-holding thread sampled, those were about half of the event loop's samples and 40% of all).

It answers as the route does (the route's own helpers on the same parsed values: the same
renderer call, image, bytes and headers; ``tests/server/test_render.py`` compares the two),
and only requests whose every parameter it parses the way the route's validation accepts:
each known parameter at most once, no other parameter, plain decimal numbers within the
route's bounds (``server.api.render_limits``, shared with the route), ``format`` png, npy or exr,
the size within ``NBRDF_MAX_RENDER_SIZE``, a built-in material whose weights are loaded
(``Catalog.loaded_weights``) and that the GL renderer takes, a GL context. Anything else (and
any error while rendering) goes to the app unchanged, where the route validates it and answers
or rejects it as always.
``NBRDF_RENDER_FAST_PATH=false`` turns it off.
"""

from __future__ import annotations

import dataclasses
import re
from urllib.parse import parse_qsl

from server.api.render_limits import BOUNDS, DEFAULT_FORMAT, DEFAULTS, FORMATS, MIN_SIZE
from server.render.gl import RenderParams

_INT = re.compile(r"[1-9][0-9]{0,5}")
_FLOAT = re.compile(r"-?[0-9]{1,7}(\.[0-9]{1,12})?")
_DEFAULTS = dataclasses.asdict(DEFAULTS)
_KEYS = {"material", "analytic", "format", *_DEFAULTS}


def parse(query: bytes, max_size: int) -> tuple[str | None, str | None, RenderParams, str] | None:
    """``(material, analytic, params, format)`` of a query string the route would accept with
    these values, or None (let the route decide)."""
    pairs = parse_qsl(query.decode("latin-1"), keep_blank_values=True)  # as Starlette's
    q = dict(pairs)
    if len(q) != len(pairs) or not q.keys() <= _KEYS or ("material" in q) == ("analytic" in q):
        return None
    values: dict = dict(_DEFAULTS)
    if "size" in q:
        if not _INT.fullmatch(q["size"]):
            return None
        values["size"] = int(q["size"])
    if not MIN_SIZE <= values["size"] <= max_size:  # the default too: the route rejects it
        return None
    for key, (lo, hi) in BOUNDS.items():
        if key in q:
            if not _FLOAT.fullmatch(q[key]) or not lo <= float(q[key]) <= hi:
                return None
            values[key] = float(q[key])
    fmt = q.get("format", DEFAULT_FORMAT)
    if fmt not in FORMATS:
        return None
    return q.get("material"), q.get("analytic"), RenderParams(**values), fmt


class RenderFastPath:
    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope["type"] == "http" and scope["method"] == "GET" and scope["path"] == "/api/render":
            response = await self._answer(scope)
            if response is not None:
                return await response(scope, receive, send)
        return await self.app(scope, receive, send)

    async def _answer(self, scope):
        from server.api.routes import render as route

        state = scope["app"].state
        renders = getattr(state, "renders", None)
        if not state.settings.render_fast_path or renders is None or not renders.available:
            return None
        parsed = parse(scope.get("query_string", b""), state.settings.max_render_size)
        if parsed is None:
            return None
        material, analytic, params, fmt = parsed
        try:
            if analytic is not None:
                ggx = route.ggx_params(analytic)
                img = await renders.ggx_async(ggx, params, display=fmt == "png")
                name = "ggx"
            else:
                w = state.catalog.loaded_weights(material)
                if w is None or not route.gl_drawable(w):
                    return None
                img = await renders.nbrdf_async(w, params, display=fmt == "png")
                name = material
            response = await route.reply_async(img, fmt, name)
        except Exception:  # the route answers it (its error, with its status), as always
            return None
        state.render_fast_path["answered"] += 1
        return response
