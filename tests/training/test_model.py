"""NBRDF model, batched form and the documented flattening order."""

from __future__ import annotations

import numpy as np
import torch

from training.conventions import directions_to_network_input
from training.model import (
    NBRDF,
    BatchedNBRDF,
    batched_forward,
    flatten_model,
    n_weights,
    unflatten,
)
from training.weights import NetworkWeights


def test_default_size_is_675_weights():
    assert NBRDF().n_weights == 675 == n_weights((21, 21))
    assert n_weights((8,)) == 6 * 8 + 8 + 8 * 3 + 3


def test_output_is_expm1_relu_of_raw():
    torch.manual_seed(0)
    m = NBRDF()
    x = torch.randn(256, 6)
    raw = m.raw(x)
    np.testing.assert_allclose(
        m(x).detach(), torch.clamp(torch.exp(raw) - 1, min=0).detach(), atol=1e-6
    )
    assert (m(x) >= 0).all()


def test_flattening_order_is_w1_b1_w2_b2_w3_b3_row_major():
    torch.manual_seed(1)
    m = NBRDF()
    flat = flatten_model(m)[0]
    l1, l2, l3 = m.layers
    np.testing.assert_array_equal(flat[:126], l1.weight.detach().reshape(-1))
    assert flat[1] == l1.weight[0, 1]  # row-major: second value is W1[out=0, in=1]
    np.testing.assert_array_equal(flat[126:147], l1.bias.detach())
    np.testing.assert_array_equal(flat[147:588], l2.weight.detach().reshape(-1))
    np.testing.assert_array_equal(flat[-3:], l3.bias.detach())
    w = m.to_weights()
    np.testing.assert_array_equal(w.flat(), flat.numpy())
    np.testing.assert_array_equal(NetworkWeights.from_flat(w.flat()).flat(), w.flat())


def test_batched_matches_single_models():
    torch.manual_seed(2)
    models = [NBRDF() for _ in range(4)]
    batched = BatchedNBRDF.from_models(models)
    x = torch.rand(4, 100, 6)
    y = batched(x)
    for k, m in enumerate(models):
        torch.testing.assert_close(y[k], m(x[k]))
        torch.testing.assert_close(batched.material(k)(x[k]), m(x[k]))
    y2 = batched_forward(batched.flat, x[0])  # shared inputs
    torch.testing.assert_close(y2[1], models[1](x[0]))


def test_unflatten_round_trip_and_gradients():
    flat = torch.randn(3, 675, requires_grad=True)
    layers = unflatten(flat)
    assert [tuple(w.shape) for w, _ in layers] == [(3, 21, 6), (3, 21, 21), (3, 3, 21)]
    batched_forward(flat, torch.rand(3, 10, 6)).sum().backward()
    assert flat.grad is not None and torch.isfinite(flat.grad).all()


def test_weights_round_trip_through_torch(blue_acrylic):
    m = NBRDF.from_weights(blue_acrylic)
    back = m.to_weights()
    for (a, b), (c, d) in zip(blue_acrylic.layers, back.layers):
        np.testing.assert_array_equal(a, c)
        np.testing.assert_array_equal(b, d)
    v = np.random.default_rng(0).normal(size=(2, 500, 3))
    v[..., 2] = np.abs(v[..., 2])
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    x = directions_to_network_input(v[0], v[1]).astype(np.float32)
    np.testing.assert_allclose(
        m(torch.from_numpy(x)).detach().numpy(), blue_acrylic.evaluate(x), rtol=1e-5, atol=1e-7
    )


def test_isotropic_nbrdf_rotation_invariant_and_nearly_reciprocal(blue_acrylic):
    """hd6 input makes any NBRDF exactly isotropic; reciprocity holds only as well as it was
    learnt (the released nets are not exactly reciprocal: measured here)."""
    rng = np.random.default_rng(3)
    v = rng.normal(size=(2, 4000, 3))
    v[..., 2] = np.abs(v[..., 2]) + 0.2
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    wi, wo = v
    a = 1.1
    rot = np.array([[np.cos(a), -np.sin(a), 0], [np.sin(a), np.cos(a), 0], [0, 0, 1]])
    f = blue_acrylic.fr(wi, wo)
    np.testing.assert_allclose(blue_acrylic.fr(wi @ rot.T, wo @ rot.T), f, rtol=1e-4, atol=1e-7)
    rel = np.abs(blue_acrylic.fr(wo, wi) - f).max(1) / np.maximum(f.max(1), 1e-4)
    assert np.median(rel) < 0.05
