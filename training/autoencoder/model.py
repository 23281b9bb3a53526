"""The NBRDF autoencoder (Sztrajman et al. 2021, section 3.2).

Input: (K, 675) flat NBRDF weights in the documented order (``training.model``). The encoder
standardises them with the training set's per-weight mean and std, then MLP -> (K, 32) latent.
With ``canonical`` the (numpy) callers first bring weights to the canonical form of
``training.autoencoder.canonical`` relative to the stored ``reference`` network.
The decoder maps a latent to standardised weights and un-standardises them, so an untrained
decoder already outputs the mean network. Activations: SiLU.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn


def mlp(widths: Sequence[int]) -> nn.Sequential:
    """Linear layers with SiLU between them (none after the last)."""
    layers: list[nn.Module] = []
    for j, (a, b) in enumerate(zip(widths[:-1], widths[1:])):
        layers.append(nn.Linear(a, b))
        if j < len(widths) - 2:
            layers.append(nn.SiLU())
    return nn.Sequential(*layers)


class NBRDFAutoencoder(nn.Module):
    """``encode``: (K, P) flat weights -> (K, latent); ``decode``: (K, latent) -> (K, P)."""

    def __init__(
        self,
        n_params: int = 675,
        latent_dim: int = 32,
        encoder_hidden: Sequence[int] = (90, 90),
        decoder_hidden: Sequence[int] = (90, 90),
    ):
        super().__init__()
        self.n_params = n_params
        self.latent_dim = latent_dim
        self.encoder = mlp([n_params, *encoder_hidden, latent_dim])
        self.decoder = mlp([latent_dim, *decoder_hidden, n_params])
        self.register_buffer("mean", torch.zeros(n_params))
        self.register_buffer("std", torch.ones(n_params))
        self.register_buffer("reference", torch.zeros(n_params))
        self.canonical = False
        self.canonical_scale = True
        """encode_numpy / Bundle.encode canonicalise inputs w.r.t. ``reference`` first"""

    def set_normalisation(self, flat: Tensor) -> None:
        """Per-weight mean/std from (K, P) training weights (std floored at 1e-3)."""
        self.mean.copy_(flat.mean(0))
        self.std.copy_(flat.std(0).clamp(min=1e-3))

    def standardise(self, flat: Tensor) -> Tensor:
        return (flat - self.mean) / self.std

    def encode(self, flat: Tensor, noise: float = 0.0) -> Tensor:
        z = self.standardise(flat)
        if noise > 0:
            z = z + noise * torch.randn_like(z)
        return self.encoder(z)

    def decode_standardised(self, latent: Tensor) -> Tensor:
        return self.decoder(latent)

    def decode(self, latent: Tensor) -> Tensor:
        return self.decoder(latent) * self.std + self.mean

    def forward(self, flat: Tensor) -> Tensor:
        return self.decode(self.encode(flat))

    def parameter_counts(self) -> dict[str, int]:
        """Trainable parameters of encoder, decoder, and the decoder in NBRDF equivalents."""
        enc = sum(p.numel() for p in self.encoder.parameters())
        dec = sum(p.numel() for p in self.decoder.parameters())
        return {
            "encoder": enc,
            "decoder": dec,
            "total": enc + dec,
            "decoder_in_nbrdfs": round(dec / self.n_params, 1),
        }
