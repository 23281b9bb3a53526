"""The NBRDF autoencoder (Sztrajman et al. 2021, section 3.2).

Input: (K, 675) flat NBRDF weights in the documented order (``training.model``). The encoder
standardises them with the training set's per-weight mean and std, then MLP -> (K, 32) latent.
With ``canonical`` the (numpy) callers first bring weights to the canonical form of
``training.autoencoder.canonical`` relative to the stored ``reference`` network.
The decoder maps a latent to standardised weights and un-standardises them, so an untrained
decoder already outputs the mean network. Activations: SiLU.

Encoder input (``encoder_input``): ``"weights"`` (the paper) feeds the standardised weights
to the encoder MLP. ``"probes"`` first evaluates each input network at a fixed set of
``n_probes`` direction pairs (local shading frame of ``training.conventions``; drawn once,
uniform in the Rusinkiewicz angles, stored in the checkpoint) and encodes the standardised
features ``log(PROBE_EPS + f_r)`` (K, 3 * n_probes). That first stage is a fixed,
differentiable function of the 675 weights that does not depend on how a network's hidden
units happen to be arranged, so independently trained networks of similar materials get
similar inputs; the decoder still outputs 675 weights.
"""

from __future__ import annotations

from collections.abc import Sequence

import torch
from torch import Tensor, nn

PROBE_EPS = 1e-2
"""offset of the probe features log(PROBE_EPS + f_r), 1/sr: resolves dim diffuse values"""


def probe_inputs(n_probes: int, seed: int = 11) -> Tensor:
    """(n_probes, 6) network inputs of fixed direction pairs, uniform in (theta_h, theta_d,
    phi_d), both directions above the horizon."""
    from training.conventions import directions_to_network_input
    from training.fit.sampling import sample_directions

    wi, wo = sample_directions(n_probes, "rusinkiewicz", seed=seed)
    return torch.as_tensor(directions_to_network_input(wi, wo), dtype=torch.float32)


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
        encoder_input: str = "weights",
        n_probes: int = 512,
        nbrdf_hidden: Sequence[int] = (21, 21),
    ):
        super().__init__()
        if encoder_input not in ("weights", "probes"):
            raise ValueError(f"encoder_input must be 'weights' or 'probes', got {encoder_input!r}")
        self.n_params = n_params
        self.latent_dim = latent_dim
        self.encoder_input = encoder_input
        self.nbrdf_hidden = tuple(nbrdf_hidden)
        n_in = n_params
        if encoder_input == "probes":
            n_in = 3 * n_probes
            self.register_buffer("probe_x", probe_inputs(n_probes))
            self.register_buffer("feat_mean", torch.zeros(n_in))
            self.register_buffer("feat_std", torch.ones(n_in))
        self.encoder = mlp([n_in, *encoder_hidden, latent_dim])
        self.decoder = mlp([latent_dim, *decoder_hidden, n_params])
        self.register_buffer("mean", torch.zeros(n_params))
        self.register_buffer("std", torch.ones(n_params))
        self.register_buffer("reference", torch.zeros(n_params))
        self.canonical = False
        self.canonical_scale = True
        """encode_numpy / Bundle.encode canonicalise inputs w.r.t. ``reference`` first"""

    def set_normalisation(self, flat: Tensor) -> None:
        """Per-weight mean/std from (K, P) training weights (std floored at 1e-3), and with
        probes the per-feature mean/std of their probe features."""
        self.mean.copy_(flat.mean(0))
        self.std.copy_(flat.std(0).clamp(min=1e-3))
        if self.encoder_input == "probes":
            with torch.no_grad():
                f = torch.cat([self.probe_features(c) for c in flat.split(256)])
            self.feat_mean.copy_(f.mean(0))
            self.feat_std.copy_(f.std(0).clamp(min=1e-3))

    def standardise(self, flat: Tensor) -> Tensor:
        return (flat - self.mean) / self.std

    def probe_features(self, flat: Tensor) -> Tensor:
        """(K, P) flat weights -> (K, 3 * n_probes) log(PROBE_EPS + f_r) at the probes."""
        from training.autoencoder.metrics import shared_input_forward

        fr = shared_input_forward(flat, self.probe_x, self.nbrdf_hidden)
        return torch.log(PROBE_EPS + fr).reshape(len(flat), -1)

    def encoder_features(self, flat: Tensor) -> Tensor:
        """What the encoder MLP sees: standardised weights or standardised probe features."""
        if self.encoder_input == "probes":
            return (self.probe_features(flat) - self.feat_mean) / self.feat_std
        return self.standardise(flat)

    def encode(self, flat: Tensor, noise: float = 0.0) -> Tensor:
        z = self.encoder_features(flat)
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
