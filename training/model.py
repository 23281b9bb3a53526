"""The NBRDF network and its batched form.

Architecture (Sztrajman et al. 2021): input 6 (h, d; see ``training.conventions``),
Linear -> ReLU -> Linear -> ReLU -> Linear, output ``max(exp(x) - 1, 0)`` = linear-RGB f_r
(no cosine). Default hidden widths (21, 21): 675 weights.

Flattening order (the "documented order" used by the autoencoder, the binary format and the
shader): for each layer in order, its weight matrix row-major in torch layout (out x in), then
its bias. For 6-21-21-3 that is W1 (21x6), b1 (21), W2 (21x21), b2 (21), W3 (3x21), b3 (3).
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from torch import Tensor, nn

from training.weights import NetworkWeights


def expm1_relu(x: Tensor) -> Tensor:
    """Output activation: max(exp(x) - 1, 0)."""
    return torch.relu(torch.expm1(x))


class NBRDF(nn.Module):
    """One material's network. ``forward(x)``: (..., 6) -> (..., 3) f_r linear RGB."""

    def __init__(self, hidden: Sequence[int] = (21, 21), anisotropic: bool = False):
        super().__init__()
        self.hidden = tuple(int(h) for h in hidden)
        self.anisotropic = anisotropic
        widths = (6, *self.hidden, 3)
        self.layers = nn.ModuleList(nn.Linear(a, b) for a, b in zip(widths[:-1], widths[1:]))

    def raw(self, x: Tensor) -> Tensor:
        """Pre-activation output (..., 3): f_r = max(expm1(raw), 0)."""
        for i, layer in enumerate(self.layers):
            x = layer(x)
            if i < len(self.layers) - 1:
                x = torch.relu(x)
        return x

    def forward(self, x: Tensor) -> Tensor:
        return expm1_relu(self.raw(x))

    def fr(self, wi: Tensor, wo: Tensor) -> Tensor:
        """(N, 3) wi, wo local frame -> (N, 3) f_r linear RGB; zero below the horizon."""
        from training.conventions import directions_to_network_input

        x = directions_to_network_input(wi, wo, self.anisotropic)
        valid = (wi[..., 2] > 0) & (wo[..., 2] > 0)
        return self(x.to(self.layers[0].weight.dtype)) * valid[..., None]

    @property
    def n_weights(self) -> int:
        return sum(p.numel() for p in self.parameters())

    def to_weights(self, name: str = "", source: str = "") -> NetworkWeights:
        layers = [
            (layer.weight.detach().cpu().numpy(), layer.bias.detach().cpu().numpy())
            for layer in self.layers
        ]
        return NetworkWeights(
            layers=[(w.astype(np.float32), b.astype(np.float32)) for w, b in layers],
            anisotropic=self.anisotropic,
            name=name,
            source=source,
        )

    @classmethod
    def from_weights(cls, weights: NetworkWeights) -> NBRDF:
        model = cls(hidden=weights.hidden, anisotropic=weights.anisotropic)
        with torch.no_grad():
            for layer, (w, b) in zip(model.layers, weights.layers):
                layer.weight.copy_(torch.from_numpy(np.ascontiguousarray(w)))
                layer.bias.copy_(torch.from_numpy(np.ascontiguousarray(b)))
        return model


def layer_shapes(hidden: Sequence[int] = (21, 21)) -> list[tuple[int, int]]:
    """(out, in) of each layer for the given hidden widths."""
    widths = (6, *hidden, 3)
    return [(b, a) for a, b in zip(widths[:-1], widths[1:])]


def n_weights(hidden: Sequence[int] = (21, 21)) -> int:
    """Number of scalars of an NBRDF with these hidden widths (675 for (21, 21))."""
    return sum(o * i + o for o, i in layer_shapes(hidden))


def unflatten(flat: Tensor, hidden: Sequence[int] = (21, 21)) -> list[tuple[Tensor, Tensor]]:
    """(K, P) or (P,) flat weights -> [(W (K, out, in), b (K, out))] in the documented order."""
    squeeze = flat.dim() == 1
    if squeeze:
        flat = flat[None]
    expected = n_weights(hidden)
    if flat.shape[-1] != expected:
        raise ValueError(f"flat weights have {flat.shape[-1]} values, expected {expected}")
    out, k = [], flat.shape[0]
    pos = 0
    for o, i in layer_shapes(hidden):
        w = flat[:, pos : pos + o * i].reshape(k, o, i)
        pos += o * i
        b = flat[:, pos : pos + o]
        pos += o
        out.append((w[0], b[0]) if squeeze else (w, b))
    return out


def flatten(layers: Sequence[tuple[Tensor, Tensor]]) -> Tensor:
    """list of (W (K, out, in), b (K, out)) -> (K, P) flat, the inverse of ``unflatten``."""
    parts = []
    for w, b in layers:
        parts += [w.reshape(w.shape[0], -1), b]
    return torch.cat(parts, -1)


def batched_raw(layers: Sequence[tuple[Tensor, Tensor]], x: Tensor) -> Tensor:
    """K networks at once. layers: (W (K, out, in), b (K, out)); x (K, N, 6) -> (K, N, 3) raw."""
    for j, (w, b) in enumerate(layers):
        x = torch.baddbmm(b[:, None, :], x, w.transpose(1, 2))  # (K, N, out)
        if j < len(layers) - 1:
            x = torch.relu(x)
    return x


def batched_forward(flat: Tensor, x: Tensor, hidden: Sequence[int] = (21, 21)) -> Tensor:
    """(K, P) flat weights, x (K, N, 6) or (N, 6) -> (K, N, 3) f_r linear RGB."""
    if x.dim() == 2:
        x = x[None].expand(flat.shape[0], -1, -1)
    return expm1_relu(batched_raw(unflatten(flat, hidden), x))


class BatchedNBRDF(nn.Module):
    """K materials' networks with stacked weights, evaluated and trained together.

    ``flat`` is a (K, P) parameter in the documented flattening order.
    ``forward(x)``: x (K, N, 6) -> (K, N, 3) f_r linear RGB.
    """

    def __init__(self, k: int, hidden: Sequence[int] = (21, 21), anisotropic: bool = False):
        super().__init__()
        self.hidden = tuple(int(h) for h in hidden)
        self.anisotropic = anisotropic
        inits = [flatten([(l.weight[None], l.bias[None]) for l in NBRDF(hidden).layers])]
        for _ in range(k - 1):
            inits.append(flatten([(l.weight[None], l.bias[None]) for l in NBRDF(hidden).layers]))
        self.flat = nn.Parameter(torch.cat(inits, 0).detach().clone())

    @property
    def k(self) -> int:
        return self.flat.shape[0]

    def raw(self, x: Tensor) -> Tensor:
        return batched_raw(unflatten(self.flat, self.hidden), x)

    def forward(self, x: Tensor) -> Tensor:
        return expm1_relu(self.raw(x))

    def material(self, index: int) -> NBRDF:
        """One material's weights as a standalone ``NBRDF``."""
        model = NBRDF(self.hidden, self.anisotropic)
        with torch.no_grad():
            for layer, (w, b) in zip(model.layers, unflatten(self.flat[index], self.hidden)):
                layer.weight.copy_(w)
                layer.bias.copy_(b)
        return model

    @classmethod
    def from_models(cls, models: Sequence[NBRDF]) -> BatchedNBRDF:
        out = cls(len(models), models[0].hidden, models[0].anisotropic)
        with torch.no_grad():
            out.flat.copy_(torch.cat([flatten_model(m) for m in models], 0))
        return out


def flatten_model(model: NBRDF) -> Tensor:
    """NBRDF -> (1, P) flat weights in the documented order."""
    return flatten([(l.weight[None], l.bias[None]) for l in model.layers]).detach()
