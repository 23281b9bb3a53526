from __future__ import annotations

import io
import zipfile

import numpy as np
import pytest

from training.formats import browser_bin, keras_h5, nbrdf_json


def test_list_materials(client):
    r = client.get("/api/materials")
    assert r.status_code == 200
    body = r.json()
    names = [m["name"] for m in body["materials"]]
    assert body["count"] == len(names) >= 159
    assert len(set(names)) == len(names)
    m = next(m for m in body["materials"] if m["name"] == "blue-acrylic")
    assert m["database"] == "merl"
    assert m["has_weights"] is True and m["decoded"] is False and m["saved"] is False
    assert m["thumbnail_url"] == "/api/render?material=blue-acrylic&size=64"
    dbs = {m["database"] for m in body["materials"]}
    assert {"merl", "rgl", "nielsen"} <= dbs


def test_get_material_and_errors(client):
    r = client.get("/api/materials/blue-acrylic")
    assert r.status_code == 200
    assert r.json()["name"] == "blue-acrylic"
    r = client.get("/api/materials/blue-acrylik")
    assert r.status_code == 404
    assert "unknown material 'blue-acrylik'" in r.json()["detail"]
    r = client.get("/api/materials/bad..name")
    assert r.status_code == 422
    assert r.json()["detail"][0]["type"] == "string_pattern_mismatch"


def test_weights_in_every_format_match_the_released_file(client, settings):
    ref = keras_h5.read(settings.data_dir / "nbrdf" / "merl" / "blue-acrylic.h5")
    r = client.get("/api/materials/blue-acrylic/weights?format=json")
    assert r.status_code == 200
    np.testing.assert_array_equal(nbrdf_json.from_document(r.json()).flat(), ref.flat())
    r = client.get("/api/materials/blue-acrylic/weights?format=bin")
    assert r.status_code == 200
    np.testing.assert_array_equal(browser_bin.from_bytes(r.content).flat(), ref.flat())
    r = client.get("/api/materials/blue-acrylic/weights?format=h5")
    assert r.status_code == 200
    assert r.content[:8] == b"\x89HDF\r\n\x1a\n"
    r = client.get("/api/materials/blue-acrylic/weights?format=npy")
    assert r.status_code == 200
    with zipfile.ZipFile(io.BytesIO(r.content)) as zf:
        files = zf.namelist()
    assert files and all(f.endswith(".npy") for f in files)
    assert 'filename="blue-acrylic.npy.zip"' in r.headers["content-disposition"]


@pytest.mark.parametrize("fmt", ["xml", ""])
def test_weights_unknown_format_is_422(client, fmt):
    r = client.get(f"/api/materials/blue-acrylic/weights?format={fmt}")
    assert r.status_code == 422
    assert r.json()["detail"][0]["loc"] == ["query", "format"]


def test_weights_unknown_material_is_404(client):
    assert client.get("/api/materials/nothing-here/weights").status_code == 404
