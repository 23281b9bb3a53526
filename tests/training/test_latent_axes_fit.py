"""The latent axes (``training.latent_axes``): the shipped document is the default bundle's
(manifest hash, principal axes and attribute directions recomputed), the attribute measures of
a Lambertian network are known in closed form, and the directions stay in distribution."""

from __future__ import annotations

import math

import numpy as np
import pytest

from training import latent_axes as la
from training.bundle import load_bundle, sha256_file


@pytest.fixture(scope="module")
def bundle():
    return load_bundle()


@pytest.fixture(scope="module")
def axes():
    return la.load_axes()


def _lambertian(rho: float) -> np.ndarray:
    """Flat 6-21-21-3 weights of f = rho / pi: zero weights, output bias log(1 + rho / pi)."""
    flat = np.zeros(6 * 21 + 21 + 21 * 21 + 21 + 21 * 3 + 3, dtype=np.float32)
    flat[-3:] = math.log1p(rho / math.pi)
    return flat


def test_the_shipped_axes_are_the_shipped_bundles(bundle, axes):
    assert axes["bundle_manifest_sha256"] == sha256_file(bundle.path / "manifest.json")
    assert axes["command"] == la.COMMAND
    assert axes["latent_dim"] == bundle.latent_dim
    mean, cov = bundle.latent_distribution()
    assert np.allclose(axes["mean"], mean)
    vecs, scales = la.principal_axes(cov)
    assert [p["name"] for p in axes["principal"]] == [f"pc{i}" for i in range(1, 9)]
    assert np.allclose([p["vector"] for p in axes["principal"]], vecs, atol=1e-9)
    assert np.allclose([p["scale"] for p in axes["principal"]], scales)


def test_attribute_directions_refit_from_the_training_split(bundle, axes):
    _, cov = bundle.latent_distribution()
    train = [m for m in bundle.materials if m.split == "train"]
    assert axes["fit"]["split"] == "train" and axes["fit"]["materials"] == len(train) == 80
    z = np.stack([m.latent for m in train]).astype(np.float64)
    dirs = la.fit_directions(z, la.measure(bundle.decode(z)), cov, axes["fit"]["ridge"])
    shipped = np.array([a["vector"] for a in axes["attributes"]])
    assert [a["name"] for a in axes["attributes"]] == list(la.ATTRIBUTES)
    assert np.allclose(shipped, dirs, atol=1e-5)
    assert np.allclose([a["scale"] for a in axes["attributes"]], la.scales(dirs, cov))
    assert all(a["definition"] == la.DEFINITIONS[a["name"]] for a in axes["attributes"])


def test_principal_axes_are_orthonormal_and_their_scale_is_the_std_along_them(bundle):
    _, cov = bundle.latent_distribution()
    vecs, scales = la.principal_axes(cov)
    assert np.allclose(vecs @ vecs.T, np.eye(len(vecs)), atol=1e-9)
    assert np.all(np.diff(scales) <= 0)
    assert np.allclose(la.scales(vecs, cov), scales)  # two ways: sqrt(v S v) = sqrt(eigenvalue)
    assert np.allclose(cov @ vecs.T, vecs.T * scales**2, atol=1e-8)


@pytest.mark.parametrize("rho", [0.05, 0.3, 0.9])
def test_a_lambertian_is_not_glossy_not_metallic_and_as_bright_as_its_albedo(rho):
    g, b, m = la.measure(_lambertian(rho)[None])[0]
    assert g == pytest.approx(math.log10(1.001), abs=0.01)  # mirror value = a Lambertian's
    assert b == pytest.approx(math.log10(rho + 1e-3), abs=0.01)
    assert m == pytest.approx(0.0, abs=0.02)  # no energy above the diffuse floor


def test_the_measures_rank_library_materials_as_expected(bundle):
    names = ("chrome", "white-diffuse-bball", "black-fabric", "white-paint")
    g, b, m = la.measure(bundle.decode(np.stack([bundle.material(n).latent for n in names]))).T
    assert g[0] > g[3] > g[1]  # chrome > paint > diffuse ball
    assert m[0] > 0.8 and m[1] < 0.3
    assert b[1] > b[2]  # white ball brighter than black fabric


def test_steps_of_the_acceptance_test_stay_in_distribution(bundle, axes):
    _, cov = bundle.latent_distribution()
    z = np.stack([m.latent for m in bundle.materials if m.split == "train"]).astype(np.float64)
    for a in axes["attributes"]:
        step = la.STEP * a["scale"] * np.asarray(a["vector"])
        assert np.all(bundle.mahalanobis(z + step) < bundle.ood_threshold), a["name"]
