from __future__ import annotations

import numpy as np
import pytest


@pytest.mark.parametrize("method", ["tsne", "pca"])
def test_embedding_matches_the_bundle(client, need_bundle, method):
    r = client.get(f"/api/embedding?method={method}")
    assert r.status_code == 200
    body = r.json()
    assert body["method"] == method
    pts = {p["name"]: p for p in body["points"] if not p["approximate"]}
    assert len(pts) == len(need_bundle.materials)
    for m in need_bundle.materials[:20]:
        want = m.tsne if method == "tsne" else m.pca
        assert (pts[m.name]["x"], pts[m.name]["y"]) == pytest.approx(want)


def test_saved_material_is_placed_near_its_source(client, need_bundle):
    z = need_bundle.material("nickel").latent
    assert (
        client.post("/api/library", json={"name": "emb-nickel", "latent": z.tolist()}).status_code
        == 201
    )
    for method in ("tsne", "pca"):
        pts = {p["name"]: p for p in client.get(f"/api/embedding?method={method}").json()["points"]}
        p, ref = pts["emb-nickel"], pts["nickel"]
        assert p["approximate"] is True and p["database"] == "user"
        xy = np.array([[q["x"], q["y"]] for q in pts.values()])
        spread = xy.std(0).mean()
        assert np.hypot(p["x"] - ref["x"], p["y"] - ref["y"]) < 0.5 * spread
    client.delete("/api/library/emb-nickel")


def test_embedding_unknown_method_is_422(client):
    r = client.get("/api/embedding?method=umap")
    assert r.status_code == 422
