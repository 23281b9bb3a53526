"""The hand-written training step (training.fit.step) against autograd on the reference loss."""

import pytest
import torch

from training.fit.config import FitConfig
from training.fit.step import loss_and_grad
from training.fit.train import init_flat, objective, train_activation
from training.model import batched_raw, n_weights, unflatten


@pytest.mark.parametrize("hidden", [(21, 21), (8,), (4, 5, 6)])
@pytest.mark.parametrize("straight_through", [True, False])
@pytest.mark.parametrize("haze_eps", [None, 1e-3])
def test_step_gradient_equals_autograd(hidden, straight_through, haze_eps):
    gen = torch.Generator().manual_seed(0)
    k, n = 3, 2000
    flat = init_flat(k, hidden, "glorot", 1)
    flat = flat + 0.05 * torch.randn(flat.shape, generator=gen)  # materials differ
    x = torch.randn(k, n, 6, generator=gen)
    cos_i = torch.rand(k, n, 1, generator=gen)
    f_true = torch.rand(k, n, 3, generator=gen) * 2
    target = torch.log1p(f_true * cos_i)
    haze = torch.log(1e-3 + f_true * cos_i)
    cfg = FitConfig(haze_eps=haze_eps, haze_weight=2.0)
    ramp = 0.7

    p = flat.clone().requires_grad_(True)
    raw = batched_raw(unflatten(p, hidden), x)
    ref, _ = objective(
        train_activation(raw, straight_through),
        cos_i,
        target,
        None if haze_eps is None else haze,
        cfg,
        ramp,
    )
    ref.sum().backward()

    packed = torch.cat([x, cos_i, target] + ([] if haze_eps is None else [haze]), 2)
    obj, grad = loss_and_grad(
        flat, hidden, packed.transpose(1, 2), straight_through, haze_eps, ramp * 2.0
    )
    assert grad.shape == (k, n_weights(hidden))
    torch.testing.assert_close(obj, ref.detach(), rtol=1e-5, atol=1e-7)
    scale = p.grad.abs().max()
    assert scale > 0
    torch.testing.assert_close(grad / scale, p.grad / scale, rtol=0, atol=1e-5)
