"""POST /api/decode, /api/interpolate, /api/generate against the real default bundle."""

from __future__ import annotations

import numpy as np
import pytest

from training.formats import nbrdf_json

BAD_JSON = {"content-type": "application/json"}


def flat(doc: dict) -> np.ndarray:
    return nbrdf_json.from_document(doc).flat()


def test_decode_equals_the_bundle_decoder(client, need_bundle):
    z = need_bundle.material("chrome").latent
    r = client.post("/api/decode", json={"latent": z.tolist()})
    assert r.status_code == 200
    body = r.json()
    # equal up to float32 rounding: torch's thread count (set by other tests) changes the order
    # of the decoder's sums
    np.testing.assert_allclose(
        flat(body["nbrdf"]), need_bundle.decode(z[None])[0], rtol=1e-6, atol=1e-7
    )
    assert body["nbrdf"]["format"] == "nbrdf" and body["nbrdf"]["hidden"] == [21, 21]
    assert body["flags"]["out_of_distribution"] is False
    assert {"mahalanobis", "non_physical", "clamped"} <= body["flags"].keys()


def test_decode_far_latent_is_flagged(client, need_bundle):
    mean, _ = need_bundle.latent_distribution()
    r = client.post("/api/decode", json={"latent": (mean + 50.0).tolist()})
    assert r.status_code == 200
    assert r.json()["flags"]["out_of_distribution"] is True


@pytest.mark.parametrize(
    "content,msg",
    [
        (b'{"latent": [' + b",".join([b"0"] * 31) + b"]}", "at least 32 items"),
        (b'{"latent": [' + b",".join([b"0"] * 33) + b"]}", "at most 32 items"),
        (
            b'{"latent": [NaN' + b",0" * 31 + b"]}",
            "'loc': ['body', 'latent', 0], 'msg': 'Input should be a finite number'",
        ),
        (
            b'{"latent": [0' + b",0" * 30 + b",Infinity]}",
            "'loc': ['body', 'latent', 31], 'msg': 'Input should be a finite number'",
        ),
        (b'{"latent": [1e39' + b",0" * 31 + b"]}", "less than or equal to"),
        (b'{"latent": "zero"}', "valid list"),
        (b'{"latent": []}', "at least 32 items"),
        (b'{"z": []}', "Field required"),
        (b"not json", "JSON decode error"),
    ],
)
def test_decode_rejects_bad_latents_with_422(client, need_bundle, content, msg):
    r = client.post("/api/decode", content=content, headers=BAD_JSON)
    assert r.status_code == 422
    assert msg in str(r.json()["detail"])


def test_interpolate_latent_space(client, need_bundle):
    za, zb = need_bundle.material("chrome").latent, need_bundle.material("blue-acrylic").latent
    r = client.post(
        "/api/interpolate", json={"a": "chrome", "b": "blue-acrylic", "t": [0, 0.25, 1]}
    )
    assert r.status_code == 200
    body = r.json()
    assert body["space"] == "latent" and body["t"] == [0, 0.25, 1]
    lat = np.array(body["latents"])
    np.testing.assert_allclose(lat[1], 0.75 * za + 0.25 * zb, rtol=1e-6, atol=1e-6)
    np.testing.assert_array_equal(lat[0], za)
    dec = need_bundle.decode(lat.astype(np.float32))
    for doc, ref in zip(body["nbrdf"], dec):
        np.testing.assert_array_equal(flat(doc), ref)
    assert len(body["flags"]) == 3


def test_interpolate_weight_space_mixes_original_weights(client, need_bundle):
    a = flat(client.get("/api/materials/chrome/weights").json())
    b = flat(client.get("/api/materials/nickel/weights").json())
    r = client.post(
        "/api/interpolate", json={"a": "chrome", "b": "nickel", "t": 0.5, "space": "weights"}
    )
    assert r.status_code == 200
    body = r.json()
    assert body["latents"] is None and body["flags"] is None
    np.testing.assert_allclose(flat(body["nbrdf"][0]), 0.5 * a + 0.5 * b, rtol=1e-6, atol=1e-7)


@pytest.mark.parametrize(
    "body,status,msg",
    [
        ({"a": "chrome", "b": "unobtainium"}, 404, "unknown material"),
        ({"a": "chrome", "b": [0.0] * 5}, 422, "at least 32 items"),
        ({"a": "chrome", "b": "nickel", "t": list(range(65))}, 422, "at most 64"),
        ({"a": "chrome", "b": "nickel", "space": "pixels"}, 422, "'latent' or 'weights'"),
        ({"a": "chrome", "b": "nickel", "t": 1e30}, 422, "less than or equal to 11"),
    ],
)
def test_interpolate_errors(client, need_bundle, body, status, msg):
    r = client.post("/api/interpolate", json=body)
    assert r.status_code == status
    assert msg in str(r.json()["detail"])


def test_generate_is_seeded_and_near_stays_near(client, need_bundle):
    a = client.post("/api/generate", json={"n": 4, "seed": 7}).json()
    b = client.post("/api/generate", json={"n": 4, "seed": 7}).json()
    c = client.post("/api/generate", json={"n": 4, "seed": 8}).json()
    za = np.array([m["latent"] for m in a["materials"]])
    assert za.shape == (4, 32)
    np.testing.assert_array_equal(za, [m["latent"] for m in b["materials"]])
    assert not np.allclose(za, [m["latent"] for m in c["materials"]])
    dec = need_bundle.decode(za.astype(np.float32))  # the same batch as the server
    for m, ref in zip(a["materials"], dec):
        np.testing.assert_array_equal(flat(m["nbrdf"]), ref)
        assert isinstance(m["flags"]["out_of_distribution"], bool)
    r = client.post("/api/generate", json={"n": 3, "seed": 1, "near": "chrome", "spread": 0.01})
    assert r.status_code == 200 and "near chrome" in r.json()["distribution"]
    z0 = need_bundle.material("chrome").latent
    mean, cov = need_bundle.latent_distribution()
    for m in r.json()["materials"]:
        assert np.linalg.norm(np.array(m["latent"]) - z0) < 0.1 * np.sqrt(np.trace(cov))


@pytest.mark.parametrize(
    "body,status",
    [({"n": 0}, 422), ({"n": 65}, 422), ({"spread": 0}, 422), ({"near": "nope"}, 404),
     ({"seed": -1}, 422)],
)  # fmt: skip
def test_generate_errors(client, need_bundle, body, status):
    assert client.post("/api/generate", json=body).status_code == status


def test_render_from_latent_equals_render_of_decoded_weights(client, need_bundle):
    z = need_bundle.material("chrome").latent.tolist()
    doc = client.post("/api/decode", json={"latent": z}).json()["nbrdf"]
    a = client.post("/api/render", json={"latent": z, "size": 24, "format": "npy"})
    b = client.post("/api/render", json={"weights": doc, "size": 24, "format": "npy"})
    assert a.status_code == b.status_code == 200
    assert a.content == b.content


def test_decode_without_the_physical_check(client, need_bundle):
    mean, _ = need_bundle.latent_distribution()
    for z, ood in ((need_bundle.material("chrome").latent, False), (mean + 50.0, True)):
        r = client.post("/api/decode?physical_check=false", json={"latent": z.tolist()})
        assert r.status_code == 200
        flags = r.json()["flags"]
        assert flags["non_physical"] is None and flags["physical_check"] == "skipped"
        assert flags["out_of_distribution"] is ood
        full = client.post("/api/decode", json={"latent": z.tolist()}).json()["flags"]
        assert flags["mahalanobis"] == pytest.approx(full["mahalanobis"])
