"""Every error is JSON ``{"detail": ...}``: service errors, validation errors, unknown routes,
oversized bodies (413, checked before the body is read) and unexpected exceptions (500)."""

from __future__ import annotations

import json
import logging

from fastapi import FastAPI, Request
from fastapi.exceptions import RequestValidationError
from fastapi.responses import JSONResponse
from starlette.exceptions import HTTPException as StarletteHTTPException

from server.services.errors import QUOTE_LIMIT, ServiceError, clip, quoted
from training.formats.errors import FormatError
from training.weights import WeightsError

log = logging.getLogger("nbrdf.server")


def _validation_detail(exc: RequestValidationError) -> list[dict]:
    """pydantic's errors, JSON-safe and short: the input as a cut ``repr`` (it may hold NaN
    or bytes), the message and the location (keys of the body are user input) cut too."""
    out = []
    for err in exc.errors():
        item = {k: err[k] for k in ("type", "loc", "msg") if k in err}
        if "loc" in item:
            item["loc"] = [clip(p, QUOTE_LIMIT) if isinstance(p, str) else p for p in item["loc"]]
        if "msg" in item:
            item["msg"] = clip(str(item["msg"]))
        if "input" in err:
            item["input"] = quoted(err["input"])
        out.append(item)
    return out


def install_error_handlers(app: FastAPI) -> None:
    @app.exception_handler(ServiceError)
    async def service_error(request: Request, exc: ServiceError) -> JSONResponse:
        return JSONResponse({"detail": clip(str(exc))}, status_code=exc.status)

    @app.exception_handler(FormatError)
    @app.exception_handler(WeightsError)
    async def bad_weights(request: Request, exc: Exception) -> JSONResponse:
        return JSONResponse({"detail": clip(f"invalid weights: {exc}")}, status_code=422)

    @app.exception_handler(RequestValidationError)
    async def invalid(request: Request, exc: RequestValidationError) -> JSONResponse:
        return JSONResponse({"detail": _validation_detail(exc)}, status_code=422)

    @app.exception_handler(StarletteHTTPException)
    async def http_error(request: Request, exc: StarletteHTTPException) -> JSONResponse:
        return JSONResponse(
            {"detail": exc.detail}, status_code=exc.status_code, headers=exc.headers
        )

    @app.exception_handler(Exception)
    async def unexpected(request: Request, exc: Exception) -> JSONResponse:
        log.exception("unhandled error on %s %s", request.method, request.url.path)
        return JSONResponse(
            {"detail": clip(f"internal error: {type(exc).__name__}: {exc}")}, status_code=500
        )


class BodyLimitMiddleware:
    """Pure ASGI: reject bodies over ``max_bytes`` with 413 JSON (Content-Length, or while
    streaming chunked bodies)."""

    def __init__(self, app, max_bytes: int):
        self.app = app
        self.max_bytes = max_bytes

    async def _reject(self, send) -> None:
        body = json.dumps({"detail": f"request body larger than {self.max_bytes} bytes"}).encode()
        await send(
            {
                "type": "http.response.start",
                "status": 413,
                "headers": [
                    (b"content-type", b"application/json"),
                    (b"content-length", str(len(body)).encode()),
                    (b"connection", b"close"),
                ],
            }
        )
        await send({"type": "http.response.body", "body": body})

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        for k, v in scope.get("headers", []):
            if k == b"content-length":
                try:
                    too_big = int(v) > self.max_bytes
                except ValueError:
                    too_big = False
                if too_big:
                    return await self._reject(send)
        seen = 0
        state = {"started": False, "rejected": False}

        async def limited_receive():
            nonlocal seen
            if state["rejected"]:
                return {"type": "http.disconnect"}
            msg = await receive()
            if msg["type"] == "http.request":
                seen += len(msg.get("body", b""))
                if seen > self.max_bytes:
                    # answer 413 now and tell the app the client went away; what the app
                    # sends afterwards is dropped
                    if not state["started"]:
                        state["rejected"] = True
                        await self._reject(send)
                    return {"type": "http.disconnect"}
            return msg

        async def guarded_send(msg):
            if state["rejected"]:
                return
            if msg["type"] == "http.response.start":
                state["started"] = True
            await send(msg)

        await self.app(scope, limited_receive, guarded_send)
