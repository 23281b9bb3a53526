"""Methods under /api (``server.api.methods``): a known path with a wrong method is 405 with
the methods the path really takes, HEAD answers wherever GET does, an unknown path is a JSON
404, whatever the method; the static mount at "/" sees none of them."""

from __future__ import annotations

import pytest


@pytest.mark.parametrize(
    "method,path,allow",
    [
        ("GET", "/api/decode", "POST"),
        ("OPTIONS", "/api/decode", "POST"),
        ("PUT", "/api/library", "GET, HEAD, POST"),
        ("DELETE", "/api/library", "GET, HEAD, POST"),
        ("POST", "/api/health", "GET, HEAD"),
        ("OPTIONS", "/api/health", "GET, HEAD"),
        ("PATCH", "/api/materials/blue-acrylic", "GET, HEAD"),
        ("PUT", "/api/library/some-name", "DELETE, GET, HEAD"),
        ("DELETE", "/api/render", "GET, HEAD, POST"),
    ],
)
def test_a_wrong_method_is_405_with_the_methods_the_path_takes(client, method, path, allow):
    r = client.request(method, path)
    assert r.status_code == 405, r.text
    assert r.headers["allow"] == allow
    assert r.headers["content-type"] == "application/json"
    assert r.json() == {"detail": "Method Not Allowed"}


@pytest.mark.parametrize(
    "url",
    [
        "/api/health",
        "/api/materials",
        "/api/materials/blue-acrylic",
        "/api/materials/blue-acrylic/weights?format=bin",
        "/api/render?material=blue-acrylic&size=16",
        "/api/materials/no-such-material",
        "/api/render?material=blue-acrylic&size=0",
    ],
)
def test_head_answers_as_get_without_a_body(client, url):
    get, head = client.get(url), client.head(url)
    assert head.status_code == get.status_code
    assert head.content == b""
    keys = ("content-type", "content-disposition")
    assert {k: head.headers.get(k) for k in keys} == {k: get.headers.get(k) for k in keys}
    if not url.startswith("/api/health"):  # health's counters may move between the two
        assert head.headers["content-length"] == str(len(get.content))


def test_head_of_a_path_without_get_is_405(client):
    r = client.head("/api/decode")
    assert r.status_code == 405 and r.headers["allow"] == "POST" and r.content == b""


@pytest.mark.parametrize("method", ["GET", "HEAD", "POST", "PUT", "DELETE", "OPTIONS"])
@pytest.mark.parametrize("path", ["/api", "/api/", "/api/nope", "/api/materials/chrome/nope"])
def test_an_unknown_api_path_is_a_json_404(client, method, path):
    r = client.request(method, path)
    assert r.status_code == 404, r.text
    assert "allow" not in r.headers
    if method != "HEAD":
        assert r.json() == {"detail": "Not Found"}


def test_paths_outside_the_api_still_reach_the_web_app(client):
    assert client.get("/").status_code == 200
    assert client.get("/api.js").status_code == 200
    assert client.head("/api.js").status_code == 200
    assert client.get("/openapi.json").status_code == 200
