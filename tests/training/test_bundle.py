"""The shipped default bundle: loads, decodes its latents to the committed reference renders,
matches the released weights, rejects corrupted copies, flags and clamps latents."""

from __future__ import annotations

import json
import shutil

import numpy as np
import pytest

from training.autoencoder.data import load_split
from training.bundle import BUNDLE_DIR, BundleError, clamp_latents, load_bundle


@pytest.fixture(scope="module")
def bundle():
    return load_bundle()


def test_bundle_contents(bundle):
    size = sum(p.stat().st_size for p in BUNDLE_DIR.iterdir() if p.is_file())
    assert size <= 5 * 1024 * 1024
    assert len(bundle.materials) == 159
    dbs = ("merl", "rgl", "nielsen")
    by_db = {db: sum(m.database == db for m in bundle.materials) for db in dbs}
    assert by_db == {"merl": 100, "rgl": 51, "nielsen": 8}
    split = load_split()
    assert sorted(m.name for m in bundle.materials if m.split == "train") == sorted(split["train"])
    assert sorted(m.name for m in bundle.materials if m.split == "test") == sorted(split["test"])
    assert all(m.split == "extra" for m in bundle.materials if m.database != "merl")
    assert bundle.split["test"] == split["test"]
    man = bundle.manifest
    assert man["command"].startswith("nbrdf ") and isinstance(man["seed"], int)
    hashes = man["inputs_sha256"]
    assert len(hashes) == 160 and all(len(h) == 64 for h in hashes.values())
    assert set(man["files"]) >= {"autoencoder.pt", "materials.json", "split.json"}
    m = bundle.material("blue-acrylic")
    assert m.latent.shape == (32,) and m.latent.dtype == np.float32
    assert all(0 <= a <= 1 for a in m.albedo_rgb)
    with pytest.raises(KeyError, match="not in the bundle"):
        bundle.material("no-such-material")


def test_reference_renders_reproduce(bundle):
    from training.autoencoder.bundle_build import REFERENCE_SIZE
    from training.autoencoder.metrics import SphereRenderer

    ref = np.load(BUNDLE_DIR / "reference_renders.npz")
    names = [str(n) for n in ref["names"]]
    lat = np.stack([bundle.material(n).latent for n in names])
    np.testing.assert_allclose(lat, ref["latents"], atol=1e-5)
    got = SphereRenderer(REFERENCE_SIZE).render_numpy(bundle.decode(lat))
    assert got.shape == ref["renders"].shape == (3, REFERENCE_SIZE, REFERENCE_SIZE, 3)
    scale = ref["renders"].max()
    np.testing.assert_allclose(got, ref["renders"], atol=1e-3 * scale, rtol=1e-3)


def test_latents_are_encodings_of_the_released_weights(bundle, released_dir):
    from training.formats import keras_h5

    names = ["blue-acrylic", "white-fabric", "alumina-oxide"]
    flat = np.stack([keras_h5.read(released_dir / f"{n}.h5").flat() for n in names])
    z = bundle.encode(flat)
    # float32 encoder: the committed latents were made with an older torch, and torch 2.15.0
    # differs from them by up to 1.6e-4 (latents are O(1); materials differ by O(1))
    stored = np.stack([bundle.material(n).latent for n in names])
    np.testing.assert_allclose(z, stored, atol=1e-3)
    w = bundle.decode_weights(z[0], name="blue-acrylic")
    assert w.hidden == (21, 21) and w.extra["decoded"] and "decoded" in w.source
    np.testing.assert_allclose(w.flat(), bundle.decode(z[:1])[0])


def test_decode_encode_reject_bad_input(bundle):
    with pytest.raises(ValueError, match="shape"):
        bundle.decode(np.zeros((2, 31)))
    with pytest.raises(ValueError, match="NaN"):
        bundle.decode(np.full((1, 32), np.nan))
    with pytest.raises(ValueError, match="shape"):
        bundle.encode(np.zeros((1, 674)))
    assert bundle.decode(np.zeros(32)).shape == (1, 675)


def test_flags_and_clamp(bundle):
    mean, cov = bundle.latent_distribution()
    assert mean.shape == (32,) and cov.shape == (32, 32)
    lib = np.stack([m.latent for m in bundle.materials if m.split == "train"][:5])
    far = mean + 25 * (lib[0] - mean)
    flags = bundle.flags(np.vstack([lib, far[None]]), clamp=True)
    assert not any(f["out_of_distribution"] for f in flags[:5])
    assert not any(f["non_physical"] for f in flags[:5])
    assert flags[-1]["out_of_distribution"] and flags[-1]["mahalanobis"] > bundle.ood_threshold
    assert flags[-1]["clamped"] and not flags[0]["clamped"]
    z, changed = clamp_latents(bundle, far[None])
    assert changed == [True]
    after = bundle.flags(z)[0]
    assert not after["non_physical"] and after["mahalanobis"] <= bundle.ood_threshold + 1e-3


def test_corrupted_or_missing_bundle_is_a_clear_error(tmp_path):
    with pytest.raises(BundleError, match="does not exist"):
        load_bundle(tmp_path / "nope")
    copy = tmp_path / "b"
    shutil.copytree(BUNDLE_DIR, copy)
    rows = json.loads((copy / "materials.json").read_text())
    rows["materials"][0]["latent"][0] += 1.0
    (copy / "materials.json").write_text(json.dumps(rows))
    with pytest.raises(BundleError, match="materials.json is corrupted"):
        load_bundle(copy)
    load_bundle(copy, verify=False)  # readable, just not the shipped one
    (copy / "autoencoder.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(BundleError, match="autoencoder.pt"):
        load_bundle(copy, verify=False)
    (copy / "split.json").unlink()
    with pytest.raises(BundleError, match="missing split.json"):
        load_bundle(copy)
