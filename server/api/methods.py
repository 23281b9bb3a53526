"""Method dispatch under ``/api`` from the app's route table, before the static mount at "/"
can see the request (it would answer a wrong method with ``Allow: GET, HEAD``, or 404).

For a path under ``/api``, asked of the app's routes (the mounts left out):
- a method a route takes goes on to the app as always;
- HEAD where a route takes GET runs the GET and sends its status and headers, no body;
- another method on a path some route has: 405 ``{"detail": "Method Not Allowed"}`` with
  ``Allow`` listing the methods the path takes (and HEAD where it takes GET);
- a path no route has: 404 ``{"detail": "Not Found"}``.
Answers have the shape of ``server.errors``' (pure ASGI: this runs outside its handlers).
"""

from __future__ import annotations

from fastapi.responses import JSONResponse
from starlette.routing import Match, Mount

PREFIX = "/api"
METHODS = ("DELETE", "GET", "HEAD", "OPTIONS", "PATCH", "POST", "PUT")


def match(routes, scope, method: str) -> Match:
    """The best match of ``scope``'s path with ``method`` among ``routes`` (FULL: a route takes
    it; PARTIAL: a route has the path but not the method)."""
    best = Match.NONE
    probe = {**scope, "method": method}
    for route in routes:
        if isinstance(route, Mount):
            continue
        m = route.matches(probe)[0]
        if m is Match.FULL:
            return m
        if m is Match.PARTIAL:
            best = m
    return best


def allowed(routes, scope) -> list[str]:
    """The methods ``scope``'s path takes, HEAD with GET."""
    out = {m for m in METHODS if match(routes, scope, m) is Match.FULL}
    if "GET" in out:
        out.add("HEAD")
    return sorted(out)


def _without_body(send):
    """``send`` that drops the body (a HEAD answer: the GET's status and headers)."""

    async def headers_only(msg) -> None:
        if msg["type"] == "http.response.body":
            msg = {**msg, "body": b""}
        await send(msg)

    return headers_only


class ApiMethods:
    def __init__(self, app, prefix: str = PREFIX):
        self.app = app
        self.prefix = prefix

    def _under(self, scope) -> bool:
        path, root = scope["path"], scope.get("root_path", "")
        if root and path.startswith(root):  # behind a proxy: the path the routes see
            path = path[len(root) :]
        return path == self.prefix or path.startswith(self.prefix + "/")

    async def __call__(self, scope, receive, send):
        if scope["type"] != "http" or not self._under(scope):
            return await self.app(scope, receive, send)
        routes = scope["app"].router.routes
        found = match(routes, scope, scope["method"])
        if found is Match.FULL:
            return await self.app(scope, receive, send)
        if scope["method"] == "HEAD":
            send = _without_body(send)
            if match(routes, scope, "GET") is Match.FULL:  # answer as the GET would
                return await self.app({**scope, "method": "GET"}, receive, send)
        if found is Match.PARTIAL:
            response = JSONResponse(
                {"detail": "Method Not Allowed"},
                status_code=405,
                headers={"Allow": ", ".join(allowed(routes, scope))},
            )
        else:
            response = JSONResponse({"detail": "Not Found"}, status_code=404)
        await response(scope, receive, send)
