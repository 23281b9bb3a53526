"""``training.energy``: the numpy energy check of ``Bundle.flags`` keeps (and improves) the
accuracy of the previous estimator (4096 cosine-weighted directions, torch).

Accuracy is measured against the mean of two independent high-count rules
(``energy.REFERENCE_RULES``, 262144 and 221184 directions per incidence) on glossy and diffuse
materials, released (the fetched library) and decoded (the committed bundle). The full table
over all materials: ``python -m training.energy`` (docs/server.md)."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from training import energy

GLOSSY = [
    "chrome",
    "nickel",
    "aluminium",
    "black-obsidian",
    "gold-metallic-paint",
    "chm_orange_rgb",
]
DIFFUSE = ["white-diffuse-bball", "beige-fabric", "spectralon_rgb", "paper_white_rgb"]


@pytest.fixture(scope="module")
def bundle():
    from training.bundle import load_bundle

    return load_bundle()


@pytest.fixture(scope="module")
def library():
    from training.library import Library

    lib = Library()
    missing = [n for n in GLOSSY + DIFFUSE if n not in lib]
    if missing:
        pytest.skip(f"released weights not fetched ({missing[:3]} ...; run `make data`)")
    return lib


def test_numpy_forward_equals_the_torch_model(bundle):
    from training.model import batched_forward

    flat = bundle.decode(np.stack([m.latent for m in bundle.materials[:3]]))
    x, _ = energy.quadrature(60.0)
    ref = batched_forward(torch.from_numpy(flat), torch.from_numpy(np.array(x))).numpy()
    np.testing.assert_allclose(energy.forward(flat, x), ref, rtol=1e-5, atol=1e-6)


def test_rule_is_fixed_and_integrates_known_cases():
    x1, w1 = energy.quadrature(30.0)
    x2, w2 = energy.quadrature(30.0)
    assert x1 is x2 and not w1.flags.writeable  # computed once, read-only
    assert len(w1) <= sum(n for _, n in energy.RULE) and (w1 > 0).all()
    # a constant f_r = 1/pi (Lambert, albedo 1) integrates to 1 at every incidence
    for t in energy.ALBEDO_THETAS_DEG:
        _, w = energy.quadrature(t)
        assert abs(w.sum() / np.pi - 1) < 2e-3, t


def _errors(flat: np.ndarray) -> dict:
    acc = energy.accuracy(flat)
    assert acc["reference_disagreement"].max() < 1e-3  # the reference is good to < 1e-3
    return acc


@pytest.mark.slow
def test_accuracy_on_released_glossy_and_diffuse_materials(library):
    flat = np.stack([library.load(n).flat() for n in GLOSSY + DIFFUSE])
    acc = _errors(flat)
    new, old = acc["this_rule"], acc["previous_4096_cosine"]
    g = len(GLOSSY)
    assert new.max() < 0.006  # absolute error at the worst incidence and channel
    # glossy: the lobes do what cosine samples cannot (5x closer, or both within 1e-3)
    assert (new[:g] < np.maximum(old[:g] / 5, 1e-3)).all()
    assert (new[g:] < old[g:] + 1e-3).all()  # diffuse: both are accurate; not worse by > 1e-3
    assert old.max() > 0.1  # (the previous estimator missed chrome / chm_orange by > 0.1)


@pytest.mark.slow
def test_accuracy_on_decoded_materials(bundle):
    names = {m.name: m for m in bundle.materials}
    picked = [names[n].latent for n in GLOSSY + DIFFUSE if n in names]
    assert len(picked) >= 6
    acc = _errors(bundle.decode(np.stack(picked)))
    new, old = acc["this_rule"], acc["previous_4096_cosine"]
    assert new.max() < 0.002 and new.max() < old.max()
    assert (new < old + 1e-3).all()


def test_flags_use_the_numpy_check_and_agree_with_the_previous_one(bundle):
    from training.autoencoder.albedo import directional_albedo as previous

    z = np.stack([m.latent for m in bundle.materials[:8]])
    flat = bundle.decode(z)
    flags = bundle.flags(z)
    new = energy.physical_check(flat)
    old_max = previous(flat, energy.ALBEDO_THETAS_DEG).max(axis=(1, 2))
    for f, n, o in zip(flags, new, old_max):
        assert f["max_albedo"] == n["max_albedo"]
        assert f["non_physical"] == n["non_physical"] == bool(o > 1 + energy.ALBEDO_TOLERANCE)
        assert abs(n["max_albedo"] - o) < 0.03


def test_physical_check_flags_nan_and_energy_gain():
    from training.weights import NetworkWeights

    rng = np.random.default_rng(0)
    n = sum(a * b + b for a, b in zip((6, 21, 21), (21, 21, 3)))
    flat = rng.normal(0, 0.05, (3, n)).astype(np.float32)
    flat[1, 5] = np.nan
    w = NetworkWeights.from_flat(flat[2])
    (w1, b1), l2, (w3, b3) = w.layers
    flat[2] = NetworkWeights(layers=[(w1, b1), l2, (w3, b3 + 2.0)]).flat()  # f_r ~ e^2 - 1
    out = energy.physical_check(flat)
    assert not out[0]["non_physical"] and out[0]["max_albedo"] < 1
    assert out[1]["nan"] and out[1]["non_physical"]
    assert out[2]["albedo_over_1"] and out[2]["non_physical"] and out[2]["max_albedo"] > 5
