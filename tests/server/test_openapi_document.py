"""The OpenAPI document says what the server does: every error status a route answers, the one
shape of each error body, the material-name pattern, the latent's 32 values, the limits the
settings set. ``test_openapi_fuzz.py`` checks the answers against it."""

from __future__ import annotations

import itertools
import re

import pytest

from training.library import validate_name

BODY = {400, 413, 422}
DOCUMENTED = {
    ("get", "/api/materials/{name}"): {404, 422},
    ("get", "/api/materials/{name}/weights"): {404, 422, 503},
    ("get", "/api/materials/{name}/lod"): {404, 422},
    ("get", "/api/materials/{name}/importance-sampling"): {404, 422, 503},
    ("post", "/api/importance-sampling"): BODY | {503},
    ("post", "/api/decode"): BODY | {503},
    ("post", "/api/interpolate"): BODY | {404, 503},
    ("post", "/api/generate"): BODY | {404, 503},
    ("get", "/api/embedding"): {422, 503},
    ("get", "/api/render"): {404, 422, 503},
    ("post", "/api/render"): BODY | {404, 503},
    ("post", "/api/library"): BODY | {409, 503},
    ("get", "/api/library/{name}"): {404, 422},
    ("delete", "/api/library/{name}"): {404, 422},
}


@pytest.fixture(scope="module")
def doc(client):
    return client.get("/openapi.json").json()


@pytest.mark.parametrize("op", sorted(DOCUMENTED), ids=" ".join)
def test_every_error_status_of_a_route_is_documented_with_its_body(doc, op):
    method, path = op
    responses = doc["paths"][path][method]["responses"]
    errors = {int(c) for c in responses if c.isdigit() and int(c) >= 400}
    assert errors == DOCUMENTED[op]
    for code in errors:
        ref = responses[str(code)]["content"]["application/json"]["schema"]["$ref"]
        want = "ValidationErrorOut" if code == 422 else "ErrorOut"
        assert ref == f"#/components/schemas/{want}", (op, code)


def test_a_422_body_is_the_validation_list_or_a_message(doc):
    detail = doc["components"]["schemas"]["ValidationErrorOut"]["properties"]["detail"]
    kinds = [s.get("type") for s in detail["anyOf"]]
    assert kinds == ["array", "string"]
    assert doc["components"]["schemas"]["ErrorOut"]["properties"]["detail"]["type"] == "string"
    assert "HTTPValidationError" not in doc["components"]["schemas"]  # nothing answers it


def _name_schema(doc) -> dict:
    return doc["paths"]["/api/materials/{name}"]["get"]["parameters"][0]["schema"]


def test_names_and_latents_are_constrained_in_the_schema(doc):
    name = _name_schema(doc)
    assert (name["minLength"], name["maxLength"]) == (1, 128) and "pattern" in name
    body = doc["components"]["schemas"]["DecodeIn"]["properties"]["latent"]
    assert (body["minItems"], body["maxItems"]) == (32, 32)
    assert body["items"]["type"] == "number" and body["items"]["maximum"] == 1e30
    save = doc["components"]["schemas"]["SaveIn"]
    assert save["properties"]["name"]["pattern"] == name["pattern"]
    assert [b["required"] for b in save["oneOf"]] == [["latent"], ["weights"]]


def _valid(name: str) -> bool:
    try:
        validate_name(name)
    except ValueError:
        return False
    return True


def test_the_name_pattern_accepts_exactly_what_validate_name_accepts(doc):
    pattern = re.compile(_name_schema(doc).get("pattern", ".*"))
    names = ["".join(p) for n in range(1, 6) for p in itertools.product("a0._-", repeat=n)]
    names += ["x" * 128, "x" * 129, "a b", "é", "A.b-c_d.", "1..2", ""]
    for name in names:
        by_schema = bool(pattern.fullmatch(name)) and len(name) <= 128
        assert by_schema == _valid(name), name


def test_limits_of_the_settings_are_in_the_schema(tmp_path):
    from server.main import create_app
    from server.settings import Settings

    db = tmp_path / "saved.sqlite3"
    app = create_app(Settings(db_path=db, use_data=False, max_render_size=64, max_batch=8))
    doc = app.openapi()
    size = [p for p in doc["paths"]["/api/render"]["get"]["parameters"] if p["name"] == "size"]
    assert size[0]["schema"]["maximum"] == 64
    schemas = doc["components"]["schemas"]
    assert schemas["RenderIn"]["properties"]["size"]["maximum"] == 64
    assert schemas["GenerateIn"]["properties"]["n"]["maximum"] == 8
    t_list = [s for s in schemas["InterpolateIn"]["properties"]["t"]["anyOf"] if "items" in s]
    assert t_list[0]["maxItems"] == 8
    assert "x-nbrdf-setting" not in str(doc)
