"""Without fetched data the catalog comes from the bundle: weights decoded from the latents
(``decoded: true``); with the render cache off every render is computed."""

from __future__ import annotations

import numpy as np
import pytest

from training.formats import browser_bin, nbrdf_json


@pytest.fixture(scope="module")
def bundle_client(tmp_path_factory):
    from fastapi.testclient import TestClient

    from server.main import create_app
    from server.settings import Settings

    tmp = tmp_path_factory.mktemp("bundle-only")
    settings = Settings(data_dir=tmp / "no-data", db_path=tmp / "s.sqlite3", render_cache=False)
    app = create_app(settings)
    with TestClient(app) as c:
        if app.state.catalog.bundle is None:
            pytest.skip("no autoencoder bundle in this checkout")
        yield c


def test_materials_come_from_the_bundle(bundle_client):
    bundle = bundle_client.app.state.catalog.bundle
    assert bundle_client.get("/api/health").json()["loaded"]["source"] == "bundle"
    body = bundle_client.get("/api/materials").json()
    assert body["source"] == "bundle" and body["count"] == len(bundle.materials)
    m = next(m for m in body["materials"] if m["name"] == "chrome")
    assert m["decoded"] is True and m["has_weights"] is False
    assert m["latent"] == pytest.approx(bundle.material("chrome").latent.tolist())


def test_weights_are_decoded_from_the_latent(bundle_client):
    bundle = bundle_client.app.state.catalog.bundle
    ref = bundle.decode(bundle.material("chrome").latent[None])[0]
    doc = bundle_client.get("/api/materials/chrome/weights?format=json").json()
    np.testing.assert_array_equal(nbrdf_json.from_document(doc).flat(), ref)
    r = bundle_client.get("/api/materials/chrome/weights?format=bin")
    np.testing.assert_array_equal(browser_bin.from_bytes(r.content).flat(), ref)


def test_render_cache_off(bundle_client):
    for _ in range(2):
        assert bundle_client.get("/api/render?material=chrome&size=16").status_code == 200
    cache = bundle_client.get("/api/health").json()["render_cache"]
    assert cache == {"enabled": False, "hits": 0, "misses": 0}
