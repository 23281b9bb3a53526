"""Monte Carlo directional albedo of K flat NBRDFs (torch), the first energy estimate.

Directional albedo a(wi) = integral over the upper hemisphere of f_r(wi, wo) cos(theta_o)
d wo, estimated with a fixed (seeded, deterministic) set of cosine-weighted directions:
a = pi * mean_k f_r(wi, wo_k). Kept for the bundle's display colours (albedo at normal
incidence) and as the cosine estimator that ``training.energy.accuracy`` compares with.
The physical-plausibility check (``Bundle.flags``, ``nbrdf ae-stability``) is
``training.energy.physical_check``: its quadrature is far more accurate on glossy materials.
"""

from __future__ import annotations

import functools
import math

import numpy as np
import torch


def cosine_directions(n: int = 4096, seed: int = 7) -> torch.Tensor:
    """(n, 3) cosine-weighted directions about +z: stratified in (u, phi), seeded."""
    gen = torch.Generator().manual_seed(seed)
    side = int(math.sqrt(n))
    i, j = torch.meshgrid(torch.arange(side), torch.arange(side), indexing="ij")
    u = (i.reshape(-1) + torch.rand(side * side, generator=gen, dtype=torch.float64)) / side
    v = (j.reshape(-1) + torch.rand(side * side, generator=gen, dtype=torch.float64)) / side
    r, phi = torch.sqrt(u), 2 * math.pi * v
    return torch.stack([r * torch.cos(phi), r * torch.sin(phi), torch.sqrt(1 - u)], -1).float()


@functools.lru_cache(maxsize=8)
def _albedo_inputs(
    thetas_deg: tuple[float, ...], n_samples: int
) -> tuple[torch.Tensor, torch.Tensor]:
    """Network inputs (T * n, 6) and upper-hemisphere mask (T * n,) of the fixed direction
    pairs: computed once, since wi (per theta) and the wo set never change."""
    from training.conventions import directions_to_network_input

    wo = cosine_directions(n_samples)
    wi = torch.cat(
        [
            torch.tensor([math.sin(math.radians(t)), 0.0, math.cos(math.radians(t))]).expand_as(wo)
            for t in thetas_deg
        ]
    )
    wo = wo.repeat(len(thetas_deg), 1)
    valid = ((wi[:, 2] > 0) & (wo[:, 2] > 0)).float()
    return directions_to_network_input(wi, wo).float(), valid


@torch.no_grad()
def directional_albedo(
    flat: np.ndarray | torch.Tensor,
    thetas_deg: tuple[float, ...] = (0.0,),
    n_samples: int = 4096,
    hidden: tuple[int, ...] = (21, 21),
) -> np.ndarray:
    """(K, P) flat weights -> (K, T, 3) directional albedo (linear RGB) at each theta_i."""
    from training.model import batched_forward

    flat_t = torch.as_tensor(np.asarray(flat, dtype=np.float32))
    x, valid = _albedo_inputs(tuple(float(t) for t in thetas_deg), n_samples)
    f = batched_forward(flat_t, x, hidden) * valid[:, None]  # (K, T * n, 3)
    k, t = flat_t.shape[0], len(thetas_deg)
    return (math.pi * f.reshape(k, t, -1, 3).mean(-2)).numpy()  # (K, T, 3)
