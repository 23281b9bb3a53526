"""One structured (JSON) log line per request: method, path, status, latency in ms."""

from __future__ import annotations

import json
import logging
import time

log = logging.getLogger("nbrdf.server.access")


class RequestLogMiddleware:
    def __init__(self, app):
        self.app = app

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http":
            return await self.app(scope, receive, send)
        t0 = time.perf_counter()
        status = {"code": 500}

        async def send_wrapper(msg):
            if msg["type"] == "http.response.start":
                status["code"] = msg["status"]
            await send(msg)

        try:
            await self.app(scope, receive, send_wrapper)
        finally:
            line = {
                "event": "request",
                "method": scope.get("method"),
                "path": scope.get("path"),
                "query": scope.get("query_string", b"").decode("latin-1")[:200],
                "status": status["code"],
                "ms": round((time.perf_counter() - t0) * 1000, 3),
            }
            log.info(json.dumps(line))
