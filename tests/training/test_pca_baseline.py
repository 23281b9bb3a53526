"""PCA baseline (Nielsen et al. 2015): grid, log-relative mapping, reconstruction, lookup."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from training.pca_baseline import PCABaseline, make_grid, table_fr, tabulate


@pytest.fixture(scope="module")
def grid():
    return make_grid()


@pytest.fixture(scope="module")
def tables(grid, released_dir):
    from training.formats import keras_h5

    names = ["blue-acrylic", "white-fabric", "chrome", "red-fabric", "gold-metallic-paint"]
    flat = np.stack([keras_h5.read(released_dir / f"{n}.h5").flat() for n in names])
    return flat, tabulate(flat, grid)


def test_grid(grid):
    assert grid.shape == (90, 45, 45)
    assert 0.5 < grid.valid.mean() < 1.0
    assert np.all(grid.wi[:, 2] > 0) and np.all(grid.wo[:, 2] > 0)
    assert np.all(grid.cos_w > 0) and len(grid.cos_w) == grid.valid.sum()


def test_mapping_round_trip_and_full_rank_reconstruction(grid, tables):
    _, t = tables
    pca = PCABaseline(grid, n_components=5).fit(t)
    np.testing.assert_allclose(pca._unmap(pca._map(t)), t, rtol=2e-3, atol=1e-5)
    # 5 training tables span a 4-D centred space: 5 components reconstruct them
    np.testing.assert_allclose(pca.reconstruct(t), t, rtol=0.02, atol=1e-3)
    err = [
        np.abs(PCABaseline(grid, k).fit(t[:4]).reconstruct(t[4:]) - t[4:]).mean() for k in (1, 3)
    ]
    assert np.all(np.isfinite(err))


def test_table_lookup_matches_the_network(grid, tables):
    from training.render import nbrdf_fr

    flat, t = tables
    rng = np.random.default_rng(0)
    wi = rng.normal(size=(400, 3))
    wo = rng.normal(size=(400, 3))
    wi[:, 2], wo[:, 2] = np.abs(wi[:, 2]) + 0.3, np.abs(wo[:, 2]) + 0.3
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    wo /= np.linalg.norm(wo, axis=1, keepdims=True)
    wi_t, wo_t = torch.from_numpy(wi).float(), torch.from_numpy(wo).float()
    looked = table_fr(t[1:2], grid)(wi_t, wo_t).numpy()[0]  # white-fabric: smooth, diffuse
    direct = nbrdf_fr(torch.from_numpy(flat[1:2]))(wi_t, wo_t).numpy()[0]
    rel = np.abs(looked - direct) / (np.abs(direct) + 2e-3)
    assert np.median(rel) < 0.01 and np.mean(rel < 0.05) > 0.95, (np.median(rel), rel.max())
    below = table_fr(t[1:2], grid)(-wi_t, wo_t)
    assert torch.all(below == 0)
