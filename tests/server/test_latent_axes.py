"""GET /api/latent-axes with the real app: the shipped principal and attribute directions of
the loaded bundle, usable by a script (move a material along an axis and decode it), and 503
without a bundle or for a bundle they were not computed for."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from training.bundle import sha256_file


def test_latent_axes(client, need_bundle):
    r = client.get("/api/latent-axes")
    assert r.status_code == 200
    body = r.json()
    assert body["latent_dim"] == 32
    assert body["bundle_manifest_sha256"] == sha256_file(need_bundle.path / "manifest.json")
    assert body["command"] == "python -m training.latent_axes"
    assert len(body["mean"]) == 32
    assert [p["name"] for p in body["principal"]] == [f"pc{i}" for i in range(1, 9)]
    scales = [p["scale"] for p in body["principal"]]
    assert scales == sorted(scales, reverse=True) and scales[-1] > 0
    assert 0 < sum(p["variance_fraction"] for p in body["principal"]) <= 1
    assert [a["name"] for a in body["attributes"]] == ["glossiness", "brightness", "metallic"]
    for axis in body["principal"] + body["attributes"]:
        assert len(axis["vector"]) == 32
        assert np.linalg.norm(axis["vector"]) == pytest.approx(1.0, abs=1e-9)
    for a in body["attributes"]:
        assert a["scale"] > 0 and a["library_std"] > 0
        assert a["definition"].startswith(("log10", "1 - pi"))
    assert body["fit"]["split"] == "train"


def test_a_script_moves_a_material_along_an_axis(client, need_bundle):
    axes = client.get("/api/latent-axes").json()
    gloss = next(a for a in axes["attributes"] if a["name"] == "glossiness")
    z = need_bundle.material("white-paint").latent.astype(np.float64)
    moved = z + 1.5 * gloss["scale"] * np.asarray(gloss["vector"])
    r = client.post("/api/decode", json={"latent": moved.tolist()})
    assert r.status_code == 200
    assert r.json()["flags"]["out_of_distribution"] is False


def test_no_bundle_is_503(tmp_path):
    from fastapi.testclient import TestClient

    from server.main import create_app
    from server.settings import Settings

    s = Settings(data_dir=tmp_path / "no-data", db_path=tmp_path / "s.sqlite3",
                 bundle_dir=tmp_path / "no-bundle", gl=False)  # fmt: skip
    with TestClient(create_app(s)) as c:
        r = c.get("/api/latent-axes")
    assert r.status_code == 503
    assert "no autoencoder bundle loaded" in r.json()["detail"]


def test_another_bundle_is_503(tmp_path, need_bundle):
    from fastapi.testclient import TestClient

    from server.main import create_app
    from server.settings import Settings

    folder = shutil.copytree(need_bundle.path, tmp_path / "bundle")
    manifest = json.loads((folder / "manifest.json").read_text())
    manifest["note"] = "a rebuilt bundle"
    (folder / "manifest.json").write_text(json.dumps(manifest))
    s = Settings(data_dir=tmp_path / "no-data", db_path=tmp_path / "s.sqlite3",
                 bundle_dir=folder, gl=False)  # fmt: skip
    with TestClient(create_app(s)) as c:
        assert c.app.state.catalog.bundle is not None
        r = c.get("/api/latent-axes")
    assert r.status_code == 503
    assert "computed for another bundle" in r.json()["detail"]


def test_wrong_method_is_405(client):
    assert client.post("/api/latent-axes", json={}).status_code == 405
