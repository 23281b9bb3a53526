"""The training step's forward and backward pass, written out by hand for K stacked NBRDFs.

Autograd on these tiny networks spends most of a step on bookkeeping and on badly shaped
kernels (per-sample rows of 21 values). Here the batch is feature-major, (K, features, N), so
each layer is one (out x in) @ (in x N) product per material, and the gradient of the loss is
written in closed form. The values are those of ``training.fit.train.objective`` on
``train_activation``; ``tests/training/fit/test_fit_step.py`` checks the gradient against autograd.

Packed batch (K, C, N), channels: 0-5 network input x, 6 cos theta_i, 7-9 target
log(1 + f_true cos), and with a haze term 10-12 log(haze_eps + f_true cos).
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor

from training.loss import eq1_target
from training.model import unflatten


def loss_and_grad(
    flat: Tensor,
    hidden: Sequence[int],
    batch: Tensor,
    straight_through: bool,
    haze_eps: float | None,
    haze_weight: float,
) -> tuple[Tensor, Tensor]:
    """(objective (K,), gradient (K, P)) for weights ``flat`` (K, P) on ``batch`` (K, C, N).

    The objective per material is mean |log(1 + f cos) - t| over pairs and channels, plus
    ``haze_weight`` * mean |log(haze_eps + f cos) - t_haze| when ``haze_eps`` is set (the
    caller passes the ramped weight). f = max(exp(z) - 1, 0); with ``straight_through`` the
    gradient is that of exp(z) - 1 everywhere (see ``train_activation``).
    """
    layers = unflatten(flat.detach(), hidden)
    x, cos_i, target = batch[:, 0:6], batch[:, 6:7], batch[:, 7:10]
    acts = [x]
    a = x
    for j, (w, b) in enumerate(layers):
        a = torch.baddbmm(b[:, :, None], w, a)  # (K, out, N)
        if j < len(layers) - 1:
            a = torch.relu_(a)
            acts.append(a)
    em1 = torch.expm1(a)  # (K, 3, N): f before the clamp
    f = torch.relu(em1)
    fc = f * cos_i
    r = eq1_target(f, cos_i) - target  # Eq. 1 before the absolute value
    n = r.shape[1] * r.shape[2]
    obj = r.abs().sum((1, 2)) / n
    d_fc = torch.sign(r) / (1.0 + fc)
    if haze_eps is not None and haze_weight > 0:
        rh = torch.log(haze_eps + fc) - batch[:, 10:13]
        obj = obj + haze_weight * rh.abs().sum((1, 2)) / n
        d_fc = d_fc + haze_weight * torch.sign(rh) / (haze_eps + fc)
    g = d_fc * cos_i * (em1 + 1.0) * (1.0 / n)  # dL/dz of the output layer
    # threshold_backward(grad, x, 0) = grad where x > 0, else 0: the ReLU's own backward
    # kernel: 52 us against about 1 ms for a boolean-mask product or torch.where on a
    # (21, 16384) batch in a scratch micro-benchmark on this machine
    if not straight_through:
        g = torch.ops.aten.threshold_backward(g, em1, 0.0)
    grads: list[Tensor] = []
    for j in range(len(layers) - 1, -1, -1):
        inp = acts[j]
        grads.append(g.sum(2))  # bias
        grads.append(torch.bmm(g, inp.transpose(1, 2)).flatten(1))  # (K, out * in)
        if j > 0:
            back = torch.bmm(layers[j][0].transpose(1, 2), g)  # (K, in, N)
            g = torch.ops.aten.threshold_backward(back, inp, 0.0)
    return obj, torch.cat(grads[::-1], 1)
