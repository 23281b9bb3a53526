"""Importance-sampling parameters: the schema document when the sampling files are built,
else 503 naming the missing file."""

from __future__ import annotations

import pytest


def test_material_parameters(client, need_bundle):
    files = client.app.state.importance.files()
    r = client.get("/api/materials/chrome/importance-sampling?model=ggx&download=true")
    if not files["labels"] and not files["predictor"]:
        assert r.status_code == 503
        assert "importance sampling is not available" in r.json()["detail"]
        return
    assert r.status_code == 200
    doc = r.json()
    assert doc["model"] == "ggx"
    assert 'filename="chrome.ggx.sampling.json"' in r.headers["content-disposition"]


def test_latent_parameters(client, need_bundle):
    z = need_bundle.material("nickel").latent.tolist()
    r = client.post("/api/importance-sampling", json={"latent": z, "model": "phong"})
    if not client.app.state.importance.files()["predictor"]:
        assert r.status_code == 503
        assert "train-is" in r.json()["detail"]
        return
    assert r.status_code == 200
    assert r.json()["model"] == "phong"


@pytest.mark.parametrize(
    "url,status",
    [
        ("/api/materials/unobtainium/importance-sampling", 404),
        ("/api/materials/chrome/importance-sampling?model=beckmann", 422),
    ],
)
def test_errors(client, url, status):
    assert client.get(url).status_code == status


def test_bad_latent_is_422(client, need_bundle):
    r = client.post("/api/importance-sampling", json={"latent": [0.0] * 3, "model": "ggx"})
    assert r.status_code == 422 and "at least 32 items" in str(r.json()["detail"])
