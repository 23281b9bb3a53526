"""Latent refinement of the autoencoder (training.autoencoder.refine) on the shipped model and
the released networks: it lowers the AE's own loss, stays inside its radius, does not depend
on the batch, and the bundle's latents are its output."""

from __future__ import annotations

from dataclasses import replace

import numpy as np
import pytest
import torch

from training.autoencoder.metrics import LitPixelLoss
from training.autoencoder.refine import RefineConfig, refine_latents, whitening
from training.autoencoder.train import decode_numpy, encode_numpy
from training.bundle import load_bundle, mahalanobis_distance

NAMES = ["blue-acrylic", "white-fabric", "alumina-oxide", "steel"]


@pytest.fixture(scope="module")
def bundle():
    return load_bundle()


@pytest.fixture(scope="module")
def flat(released_dir):
    from training.formats import keras_h5

    return np.stack([keras_h5.read(released_dir / f"{n}.h5").flat() for n in NAMES])


def _loss(bundle, flat, z) -> np.ndarray:
    fn = LitPixelLoss(64, 45.0)
    with torch.no_grad():
        pred = fn.images(torch.as_tensor(decode_numpy(bundle.model, z)))
        return fn.per_material(pred, fn.images(torch.as_tensor(flat)), True).numpy()


def test_whitening_gives_the_bundle_mahalanobis_distance(bundle):
    mean, cov = bundle.latent_distribution()
    w, _ = whitening(mean, cov)
    z = np.random.default_rng(0).normal(mean, 1.0, (5, len(mean)))
    u = (torch.as_tensor(z, dtype=torch.float32) - torch.as_tensor(mean).float()) @ w
    np.testing.assert_allclose(u.norm(dim=1).numpy(), bundle.mahalanobis(z), rtol=1e-3)
    np.testing.assert_allclose(mahalanobis_distance(z, mean, cov), bundle.mahalanobis(z))


def test_refinement_lowers_the_loss_and_respects_the_radius(bundle, flat):
    mean, cov = bundle.latent_distribution()
    z0 = encode_numpy(bundle.model, flat)
    cfg = RefineConfig.from_dict(bundle.refine)
    z = refine_latents(bundle.model, flat, z0, mean, cov, cfg)
    before, after = _loss(bundle, flat, z0), _loss(bundle, flat, z)
    assert np.all(after < before), (before, after)
    assert np.mean(after) < 0.8 * np.mean(before)
    assert np.all(bundle.mahalanobis(z) <= cfg.radius * (1 + 1e-4))
    tight = refine_latents(bundle.model, flat, z0, mean, cov, replace(cfg, radius=2.0, steps=20))
    assert np.all(bundle.mahalanobis(tight) <= 2.0 * (1 + 1e-4))
    assert np.array_equal(
        refine_latents(bundle.model, flat, z0, mean, cov, replace(cfg, steps=0)), z0
    )
    assert all(not p.requires_grad or p.grad is None for p in bundle.model.parameters())


def test_refinement_does_not_depend_on_the_batch(bundle, flat):
    mean, cov = bundle.latent_distribution()
    cfg = replace(RefineConfig.from_dict(bundle.refine), steps=30)
    z0 = encode_numpy(bundle.model, flat)
    together = refine_latents(bundle.model, flat, z0, mean, cov, cfg)
    alone = np.concatenate(
        [
            refine_latents(bundle.model, flat[i : i + 1], z0[i : i + 1], mean, cov, cfg)
            for i in range(len(flat))
        ]
    )
    np.testing.assert_allclose(together, alone, atol=1e-4)


def test_refine_rejects_mismatched_shapes(bundle, flat):
    mean, cov = bundle.latent_distribution()
    with pytest.raises(ValueError, match="must match"):
        refine_latents(bundle.model, flat, np.zeros((1, 32), np.float32), mean, cov)


def test_bundle_latents_are_refined_and_inside_the_training_region(bundle):
    assert bundle.refine is not None and bundle.refine["steps"] > 0
    z = np.stack([m.latent for m in bundle.materials])
    assert np.all(bundle.mahalanobis(z) <= bundle.refine["radius"] * (1 + 1e-3))
    assert bundle.refine["radius"] < bundle.ood_threshold
