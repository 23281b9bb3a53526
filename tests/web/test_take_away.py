"""The material view's take-away links in headless Chromium against a real uvicorn: the
"Copy GLSL snippet" text is the GLSL endpoint's answer byte for byte, and the downloads list
links the GLSL and MERL exports."""

from __future__ import annotations

import httpx
from test_app import A, rendered


def test_glsl_snippet_is_the_endpoint_and_a_download(open_page, server):
    p = open_page()
    p.open(f"/?material={A}")
    rendered(p.page, "#sphere", A)
    p.page.click("#copy-glsl")
    p.page.wait_for_function("document.querySelector('#glsl-snippet').value.length > 0")
    snippet = p.page.input_value("#glsl-snippet")
    served = httpx.get(f"{server}/api/materials/{A}/glsl?target=webgl2")
    assert served.status_code == 200
    assert snippet == served.text
    assert "wo towards the viewer, both unit vectors pointing away from the surface" in snippet
    links = p.page.eval_on_selector_all(
        "#downloads a[href]", "as => as.map(a => [a.textContent, a.getAttribute('href')])"
    )
    hrefs = dict(links)
    assert hrefs["GLSL (WebGL2, the snippet below)"] == f"/api/materials/{A}/glsl?target=webgl2"
    assert hrefs["GLSL (desktop GL 3.3)"] == f"/api/materials/{A}/glsl?target=gl330"
    assert hrefs[".binary (MERL table, 35 MB)"] == f"/api/materials/{A}/weights?format=binary"
    head = httpx.head(server + hrefs["GLSL (desktop GL 3.3)"])
    assert head.status_code == 200 and head.headers["content-type"].startswith("text/plain")
