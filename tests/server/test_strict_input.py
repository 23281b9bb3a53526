"""Strict parsing: integers in queries are digits, numbers in bodies are JSON numbers (latents
too), and an error quotes at most a short prefix of what was sent."""

from __future__ import annotations

import pytest

ZERO = [0.0] * 32
LONG = "a" * 10_000


@pytest.mark.parametrize("size", ["3_2", "+32", " 32", "32 ", "32.0", "0x20", "３２"])
def test_integer_query_parameters_take_digits_only(client, size):
    r = client.get("/api/render", params={"material": "blue-acrylic", "size": size})
    assert r.status_code == 422, r.text
    assert r.json()["detail"][0]["loc"] == ["query", "size"]


@pytest.mark.parametrize(
    "params",
    [{"pixels": "6_4"}, {"pixels": "+64"}, {"budget": "0_1"}, {"budget": " 0.1"}],
)
def test_lod_numbers_are_written_plainly(client, params):
    r = client.get("/api/materials/blue-acrylic/lod", params=params)
    assert r.status_code == 422, r.text
    assert r.json()["detail"][0]["loc"] == ["query", *params]


@pytest.mark.parametrize("theta", ["4_5", "+45", " 45"])
def test_number_query_parameters_take_decimals_only(client, theta):
    r = client.get("/api/render", params={"material": "blue-acrylic", "light_theta": theta})
    assert r.status_code == 422, r.text


def test_plain_numbers_are_still_taken(client):
    q = {"material": "blue-acrylic", "size": "032", "light_theta": "45", "light_phi": "-1e1"}
    r = client.get("/api/render", params=q)
    assert r.status_code == 200 and r.content[:4] == b"\x89PNG"
    r = client.get("/api/materials/blue-acrylic/lod", params={"pixels": "64", "budget": ".1"})
    assert r.status_code in (200, 404), r.text  # 404: no LOD table in this checkout


@pytest.mark.parametrize("value", [True, "1.5", None, [0.5]])
@pytest.mark.parametrize(
    "url,extra",
    [
        ("/api/decode", {}),
        ("/api/importance-sampling", {}),
        ("/api/library", {"name": "strict-latent"}),
        ("/api/render", {"size": 8}),
        ("/api/interpolate", {"a": "blue-acrylic"}),
    ],
)
def test_latent_values_must_be_json_numbers(client, need_bundle, url, extra, value):
    key = "b" if url == "/api/interpolate" else "latent"
    r = client.post(url, json={**extra, key: [value] * 32})
    assert r.status_code == 422, r.text
    assert isinstance(r.json()["detail"], list)


def test_integer_latents_are_numbers(client, need_bundle):
    r = client.post("/api/decode", json={"latent": [0] * 32})
    assert r.status_code == 200
    assert r.json() == client.post("/api/decode", json={"latent": ZERO}).json()


@pytest.mark.parametrize(
    "body",
    [
        {"size": True},
        {"size": "16"},
        {"size": 16.5},
        {"exposure": False},
        {"exposure": "1"},
        {"light_theta": "45"},
        {"format": 1},
    ],
)
def test_body_numbers_reject_booleans_and_strings(client, body):
    r = client.post("/api/render", json={"material": "blue-acrylic", "size": 8, **body})
    assert r.status_code == 422, r.text


def test_whole_numbers_are_integers_in_bodies(client):
    a = client.post("/api/render", json={"material": "blue-acrylic", "size": 8.0})
    b = client.post("/api/render", json={"material": "blue-acrylic", "size": 8})
    assert a.status_code == b.status_code == 200 and a.content == b.content


def test_generate_counts_are_integers(client, need_bundle):
    for bad in (True, "2", 2.5):
        assert client.post("/api/generate", json={"n": bad}).status_code == 422, bad
    assert client.post("/api/generate", json={"n": 2.0, "seed": 1}).status_code == 200


def _short(r, quoted: int = 60) -> None:
    """At most ``quoted`` characters of the input, a few hundred bytes per error."""
    detail = r.json()["detail"]
    entries = len(detail) if isinstance(detail, list) else 1
    assert len(r.content) < 500 * entries, (r.status_code, len(r.content), r.text[:300])
    assert "a" * (quoted + 1) not in r.text, r.text


@pytest.mark.parametrize(
    "method,url,kw",
    [
        ("GET", f"/api/materials/{LONG}", {}),
        ("GET", f"/api/materials/{LONG}/weights", {}),
        ("GET", f"/api/materials/{LONG}/lod", {}),
        ("GET", f"/api/materials/{LONG}/importance-sampling", {}),
        ("GET", f"/api/library/{LONG}", {}),
        ("DELETE", f"/api/library/{LONG}", {}),
        ("GET", f"/api/benchmarks/files/{LONG}", {}),
        ("GET", "/api/render", {"params": {"material": LONG}}),
        ("GET", "/api/render", {"params": {"analytic": LONG}}),
        ("GET", "/api/render", {"params": {"analytic": "ggx:" + LONG}}),
        ("GET", "/api/render", {"params": {"material": "blue-acrylic", "size": LONG}}),
        ("GET", "/api/materials/blue-acrylic/lod", {"params": {"lighting": LONG}}),
        ("GET", "/api/materials/blue-acrylic/lod", {"params": {"cost_model": LONG}}),
        ("GET", "/api/embedding", {"params": {"method": LONG}}),
        ("POST", "/api/library", {"json": {"name": LONG, "latent": ZERO}}),
        ("POST", "/api/render", {"json": {"material": LONG}}),
        ("POST", "/api/generate", {"json": {"near": LONG}}),
        ("POST", "/api/interpolate", {"json": {"a": LONG, "b": "blue-acrylic"}}),
        ("POST", "/api/decode", {"json": {"latent": ZERO, LONG: 1}}),
        ("POST", "/api/decode", {"json": {"latent": [LONG] * 32}}),
    ],
)
def test_errors_quote_at_most_a_short_prefix_of_the_input(client, method, url, kw):
    r = client.request(method, url, **kw)
    assert 400 <= r.status_code < 500, r.text[:300]
    _short(r)


def test_an_invalid_weights_document_is_not_echoed(client):
    """The reader's message (``training.formats``) is cut to ``MESSAGE_CHARS`` here."""
    from server.services.errors import MESSAGE_CHARS

    doc = client.get("/api/materials/blue-acrylic/weights").json()
    doc["layers"][0]["bias"][0] = LONG
    r = client.post("/api/render", json={"weights": doc, "size": 8})
    assert r.status_code == 422 and r.json()["detail"].startswith("invalid weights")
    _short(r, quoted=MESSAGE_CHARS)
