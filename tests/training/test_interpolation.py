"""Latent vs direct interpolation, smoothness measure, deterministic material maps."""

from __future__ import annotations

import numpy as np
import pytest

from training.embedding import pca_2d, tsne_2d
from training.interpolation import display_images, interpolate_pair, lerp, smoothness


def test_lerp_and_smoothness_of_an_even_ramp():
    path = lerp(np.zeros(3), np.ones(3), 5)
    assert np.allclose(path[0], 0) and np.allclose(path[-1], 1) and np.allclose(path[2], 0.5)
    imgs = np.linspace(0, 1, 6)[:, None, None, None] * np.ones((6, 4, 4, 3))
    s = smoothness(imgs)
    assert s["spread"] == pytest.approx(0, abs=1e-9) and s["max_over_mean"] == pytest.approx(1)
    jumpy = imgs.copy()
    jumpy[3:] = jumpy[3:] + 0.5
    assert smoothness(jumpy)["max_over_mean"] > 2


def test_interpolate_pair_endpoints(released_dir):
    from training.bundle import load_bundle
    from training.formats import keras_h5

    bundle = load_bundle()
    a = keras_h5.read(released_dir / "blue-acrylic.h5").flat()
    b = keras_h5.read(released_dir / "white-fabric.h5").flat()
    res = interpolate_pair(bundle, a, b, steps=4)
    flats, imgs, sm = res["direct"]
    assert flats.shape == (4, 675) and imgs.shape == (4, 64, 64, 3)
    np.testing.assert_allclose(flats[0], a) and np.testing.assert_allclose(flats[-1], b)
    lat_flats = res["latent"][0]
    # encoded as one batch, as interpolate_pair does (the refinement's float rounding depends
    # on the batch: alone, a's refined network differs by up to about 1e-4 relative)
    start = bundle.decode(bundle.encode(np.stack([a, b]))[:1])[0]
    np.testing.assert_allclose(lat_flats[0], start, atol=1e-5)
    np.testing.assert_allclose(lat_flats[0], bundle.decode(bundle.encode(a[None]))[0], atol=1e-3)
    assert len(sm["steps"]) == 3 and sm["max"] > 0
    np.testing.assert_allclose(res["latent"][1][-1], display_images(lat_flats[-1:])[0], atol=1e-6)


def test_maps_deterministic_for_a_seed():
    z = np.random.default_rng(0).normal(size=(30, 32))
    a, b = tsne_2d(z, seed=3), tsne_2d(z, seed=3)
    np.testing.assert_array_equal(a, b)
    p = pca_2d(z)
    assert p.shape == (30, 2)
    np.testing.assert_array_equal(p, pca_2d(z))
    np.testing.assert_allclose(np.abs(pca_2d(-z)), np.abs(p), atol=1e-9)
    with pytest.raises(ValueError, match="at least 4"):
        tsne_2d(z[:3])
