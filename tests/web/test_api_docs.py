"""``/docs`` and ``/redoc`` render in headless Chromium from the server alone: every request
goes to the app (any other host is refused here, as it would be offline) and none fails."""

from __future__ import annotations

from urllib.parse import urlparse

import pytest


@pytest.mark.parametrize(
    "path, rendered",
    [
        ("/docs", "document.querySelector('.swagger-ui .info .title')?.textContent"),
        ("/redoc", "document.querySelector('.api-info h1, h1')?.textContent"),
    ],
)
def test_api_docs_render_offline(open_page, server, path, rendered):
    p = open_page()
    page = p.page
    host = urlparse(server).netloc
    elsewhere: list[str] = []
    failed: list[str] = []

    def route(r):
        if urlparse(r.request.url).netloc == host:
            r.continue_()
        else:
            elsewhere.append(r.request.url)
            r.abort()

    page.route("**/*", route)
    page.on("requestfailed", lambda r: failed.append(r.url))
    page.on("response", lambda r: r.status >= 400 and failed.append(f"{r.status} {r.url}"))
    page.goto(server + path, wait_until="commit")
    page.wait_for_function(f"({rendered} || '').includes('nbrdf-explorer')")
    assert not elsewhere and not failed
