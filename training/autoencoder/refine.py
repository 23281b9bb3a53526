"""Latent refinement: the encoder's latent, improved by gradient steps on the AE's own loss.

The trained encoder is amortised: one forward pass guesses the latent of a network it has never
seen. PCA, the baseline, projects each table optimally onto its components. Refinement gives
the autoencoder the same chance: starting from the encoder's latent z0, Adam minimises the
autoencoder's training loss (``LitPixelLoss``: gamma-tonemapped 64 x 64 sphere renders, light at
the training inclination, relative per material when the model was trained so) between the
decoded network and the input network, over the latent only (decoder fixed).

Frame of the optimisation: whitened latent coordinates u = (z - mean) W with W W^T = cov^-1
(mean, cov of the augmented training latents, as in ``latent_stats.json``), so a step of
``lr`` is ``lr`` standard deviations in every direction and ``|u|`` is the Mahalanobis
distance. After every step u is projected onto the ball |u| <= ``radius`` (default: the
largest distance of a training material's encoder latent), so refined latents stay inside the
region the decoder was trained on and are not flagged out of distribution.

Each material's loss is summed, not averaged, over the batch: a material's refined latent does
not depend on which other materials are refined with it (up to float rounding).
"""

from __future__ import annotations

from dataclasses import asdict, dataclass

import numpy as np
import torch

from training.autoencoder.metrics import LitPixelLoss
from training.autoencoder.model import NBRDFAutoencoder


@dataclass(frozen=True)
class RefineConfig:
    steps: int = 100
    """Adam steps on the latent (0 = the encoder's latent unchanged)"""
    lr: float = 0.05
    """Adam step size in whitened latent units (standard deviations of the training latents)"""
    radius: float | None = None
    """largest Mahalanobis distance a refined latent may have; None = no bound"""
    render_size: int = 64
    """sphere image side of the loss"""
    light_theta_deg: float = 45.0
    """light inclination of the loss (the autoencoder's training view)"""
    relative_loss: bool = True
    """per-material relative MSE (as ``AEConfig.relative_loss``)"""
    highlight_patch: int = 0
    """highlight patch of the loss (as ``AEConfig.highlight_patch``; 0 = none)"""
    highlight_patch_render_size: int = 512
    """as ``AEConfig.highlight_patch_render_size``"""
    highlight_patch_weight: float = 1.0
    """as ``AEConfig.highlight_patch_weight``"""

    def to_dict(self) -> dict:
        return asdict(self)

    @classmethod
    def from_dict(cls, d: dict) -> RefineConfig:
        return cls(**{k: v for k, v in d.items() if k in cls.__dataclass_fields__})


def whitening(mean: np.ndarray, cov: np.ndarray) -> tuple[torch.Tensor, torch.Tensor]:
    """(W, W_inv) float32 with u = (z - mean) @ W whitened and z = mean + u @ W_inv; the same
    regularised covariance as ``training.latent_stats.mahalanobis_distance``, so |u| is that
    distance."""
    cov = np.asarray(cov, np.float64)
    d = len(cov)
    ev, evec = np.linalg.eigh(cov + 1e-6 * np.eye(d) * np.trace(cov) / d)
    ev = np.maximum(ev, 1e-12)
    w = evec / np.sqrt(ev)
    w_inv = (evec * np.sqrt(ev)).T
    return torch.as_tensor(w, dtype=torch.float32), torch.as_tensor(w_inv, dtype=torch.float32)


def refine_latents(
    model: NBRDFAutoencoder,
    flat: np.ndarray,
    z0: np.ndarray,
    mean: np.ndarray,
    cov: np.ndarray,
    cfg: RefineConfig = RefineConfig(),
    chunk: int = 64,
) -> np.ndarray:
    """(K, 675) input networks and their (K, latent) encoder latents -> (K, latent) float32
    refined latents. The model is left unchanged (its parameters are not trained)."""
    flat = np.asarray(flat, np.float32)
    z0 = np.asarray(z0, np.float32)
    if flat.ndim != 2 or z0.ndim != 2 or len(flat) != len(z0):
        raise ValueError(f"flat (K, P) and z0 (K, latent) must match, got {flat.shape}, {z0.shape}")
    if cfg.steps <= 0 or len(flat) == 0:
        return z0.copy()
    loss_fn = LitPixelLoss(
        cfg.render_size,
        cfg.light_theta_deg,
        (0.0,),
        model.nbrdf_hidden,
        patch=cfg.highlight_patch,
        patch_render_size=cfg.highlight_patch_render_size,
        patch_weight=cfg.highlight_patch_weight,
    )
    w, w_inv = whitening(mean, cov)
    m = torch.as_tensor(np.asarray(mean), dtype=torch.float32)
    was_training = model.training
    model.eval()
    flags = [p.requires_grad for p in model.parameters()]
    for p in model.parameters():
        p.requires_grad_(False)
    try:
        out = [
            _refine_chunk(model, loss_fn, flat[i : i + chunk], z0[i : i + chunk], m, w, w_inv, cfg)
            for i in range(0, len(flat), chunk)
        ]
    finally:
        for p, f in zip(model.parameters(), flags):
            p.requires_grad_(f)
        model.train(was_training)
    return np.concatenate(out).astype(np.float32)


def _refine_chunk(model, loss_fn, flat, z0, m, w, w_inv, cfg: RefineConfig) -> np.ndarray:
    with torch.no_grad():
        target = loss_fn.images(torch.as_tensor(flat))
    u = ((torch.as_tensor(z0) - m) @ w).clone().requires_grad_(True)
    opt = torch.optim.Adam([u], lr=cfg.lr)
    for _ in range(cfg.steps):
        opt.zero_grad()
        pred = loss_fn.images(model.decode(m + u @ w_inv))
        loss_fn.per_material(pred, target, cfg.relative_loss).sum().backward()
        opt.step()
        if cfg.radius is not None:
            with torch.no_grad():
                norm = u.norm(dim=1, keepdim=True).clamp_min(1e-12)
                u.mul_(torch.clamp(cfg.radius / norm, max=1.0))
    with torch.no_grad():
        return (m + u @ w_inv).numpy()


@dataclass(frozen=True)
class LatentPrior:
    """The training-latent distribution that refinement (and the OOD flags) refer to."""

    mean: np.ndarray
    """(latent,) mean of the augmented training latents"""
    cov: np.ndarray
    """(latent, latent) their covariance"""
    train_max_distance: float
    """largest Mahalanobis distance of a training material's (unpermuted) encoder latent"""
    n: int
    """number of augmented training latents"""


def latent_prior(
    model: NBRDFAutoencoder, data, extra_data: bool, permutations: bool
) -> LatentPrior:
    """Encoder latents of the training networks (``data``: ``training.autoencoder.data.AEData``;
    the RGB permutations and extra databases as the model was trained) -> their distribution."""
    from training.autoencoder.train import encode_numpy
    from training.latent_stats import mahalanobis_distance

    aug = data.augmented(data.train_names(extra_data), permutations)
    z = encode_numpy(model, aug).astype(np.float64)
    mean, cov = z.mean(0), np.cov(z, rowvar=False)
    # the first rows of ``aug`` are the training split, unpermuted (PERMUTATIONS[0] = identity)
    z_train = z[: len(data.split["train"])]
    far = float(mahalanobis_distance(z_train, mean, cov).max())
    return LatentPrior(mean=mean, cov=cov, train_max_distance=far, n=len(z))


def refine_config_for(ae_cfg, prior: LatentPrior, steps: int = 100) -> RefineConfig:
    """The refinement of the shipped bundle for a model trained under ``ae_cfg`` (AEConfig):
    its loss view and relative loss, radius = ``prior.train_max_distance``."""
    return RefineConfig(
        steps=steps,
        radius=prior.train_max_distance,
        render_size=ae_cfg.render_size,
        light_theta_deg=ae_cfg.light_theta_deg,
        relative_loss=ae_cfg.relative_loss,
        highlight_patch=ae_cfg.highlight_patch,
        highlight_patch_render_size=ae_cfg.highlight_patch_render_size,
        highlight_patch_weight=ae_cfg.highlight_patch_weight,
    )
