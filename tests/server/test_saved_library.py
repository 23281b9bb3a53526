from __future__ import annotations

import numpy as np
import pytest

from training.formats import nbrdf_json


@pytest.fixture(scope="module")
def doc(client):
    d = client.get("/api/materials/nickel/weights").json()
    d["layers"][-1]["bias"] = [b + 0.25 for b in d["layers"][-1]["bias"]]  # a new material
    return d


def test_save_list_get_delete(client, doc):
    r = client.post("/api/library", json={"name": "my-nickel", "weights": doc})
    assert r.status_code == 201, r.text
    body = r.json()
    assert body["name"] == "my-nickel" and body["hidden"] == [21, 21]
    assert body["latent"] is None and body["url"] == "/api/materials/my-nickel"
    r = client.get("/api/library")
    assert r.status_code == 200
    assert "my-nickel" in [m["name"] for m in r.json()["materials"]]
    mats = {m["name"]: m for m in client.get("/api/materials").json()["materials"]}
    assert mats["my-nickel"]["saved"] is True and mats["my-nickel"]["database"] == "user"
    got = client.get("/api/materials/my-nickel/weights").json()
    np.testing.assert_array_equal(
        nbrdf_json.from_document(got).flat(), nbrdf_json.from_document(doc).flat()
    )
    assert got["name"] == "my-nickel"
    assert client.get("/api/render?material=my-nickel&size=16").status_code == 200
    r = client.delete("/api/library/my-nickel")
    assert r.status_code == 200 and r.json() == {"deleted": "my-nickel"}
    assert client.get("/api/materials/my-nickel").status_code == 404
    assert client.delete("/api/library/my-nickel").status_code == 404


def test_names_are_validated_and_unique(client, doc):
    assert client.post("/api/library", json={"name": "dup", "weights": doc}).status_code == 201
    r = client.post("/api/library", json={"name": "dup", "weights": doc})
    assert r.status_code == 409 and "exists" in r.json()["detail"]
    r = client.post("/api/library", json={"name": "chrome", "weights": doc})
    assert r.status_code == 409 and "built-in" in r.json()["detail"]
    for bad in ["../etc", "a b", "-x", "x" * 200]:
        r = client.post("/api/library", json={"name": bad, "weights": doc})
        assert r.status_code == 422, bad
    client.delete("/api/library/dup")


def test_save_needs_exactly_one_source(client, doc):
    r = client.post("/api/library", json={"name": "none"})
    assert r.status_code == 422 and "exactly one" in r.json()["detail"]
    r = client.post("/api/library", json={"name": "both", "weights": doc, "latent": [0.0] * 32})
    assert r.status_code == 422 and "exactly one" in r.json()["detail"]
    bad = dict(doc, hidden=[21])
    r = client.post("/api/library", json={"name": "broken", "weights": bad})
    assert r.status_code == 422 and "invalid weights" in r.json()["detail"]


def test_save_from_latent(client, need_bundle):
    z = client.get("/api/materials/chrome").json()["latent"]
    r = client.post("/api/library", json={"name": "from-latent", "latent": z})
    assert r.status_code == 201
    assert np.allclose(r.json()["latent"], z)
    r = client.post("/api/library", json={"name": "short", "latent": z[:-1]})
    assert r.status_code == 422 and "at least 32 items" in str(r.json()["detail"])
    client.delete("/api/library/from-latent")
