"""Monte Carlo directional albedo of K flat NBRDFs and the physical-plausibility check.

Directional albedo a(wi) = integral over the upper hemisphere of f_r(wi, wo) cos(theta_o)
d wo, estimated with a fixed (seeded, deterministic) set of cosine-weighted directions:
a = pi * mean_k f_r(wi, wo_k). A material is flagged non-physical when its weights or values
are NaN/Inf, a value is negative, or the albedo at any tested incidence exceeds 1 (plus the
Monte Carlo tolerance).
"""

from __future__ import annotations

import math

import numpy as np
import torch

ALBEDO_THETAS_DEG = (0.0, 30.0, 60.0, 80.0)
"""incident inclinations of the energy check"""
ALBEDO_TOLERANCE = 0.02
"""albedo above 1 + this counts as non-physical (the estimate's noise is well below it)"""


def cosine_directions(n: int = 4096, seed: int = 7) -> torch.Tensor:
    """(n, 3) cosine-weighted directions about +z: stratified in (u, phi), seeded."""
    gen = torch.Generator().manual_seed(seed)
    side = int(math.sqrt(n))
    i, j = torch.meshgrid(torch.arange(side), torch.arange(side), indexing="ij")
    u = (i.reshape(-1) + torch.rand(side * side, generator=gen, dtype=torch.float64)) / side
    v = (j.reshape(-1) + torch.rand(side * side, generator=gen, dtype=torch.float64)) / side
    r, phi = torch.sqrt(u), 2 * math.pi * v
    return torch.stack([r * torch.cos(phi), r * torch.sin(phi), torch.sqrt(1 - u)], -1).float()


@torch.no_grad()
def directional_albedo(
    flat: np.ndarray | torch.Tensor,
    thetas_deg: tuple[float, ...] = (0.0,),
    n_samples: int = 4096,
    hidden: tuple[int, ...] = (21, 21),
) -> np.ndarray:
    """(K, P) flat weights -> (K, T, 3) directional albedo (linear RGB) at each theta_i."""
    from training.render import nbrdf_fr

    flat_t = torch.as_tensor(np.asarray(flat, dtype=np.float32))
    wo = cosine_directions(n_samples)
    fr = nbrdf_fr(flat_t, hidden)
    out = []
    for th in thetas_deg:
        t = math.radians(th)
        wi = torch.tensor([math.sin(t), 0.0, math.cos(t)]).expand_as(wo)
        out.append(math.pi * fr(wi, wo).mean(-2))  # (K, 3)
    return torch.stack(out, 1).numpy()


def physical_check(flat: np.ndarray, hidden: tuple[int, ...] = (21, 21)) -> list[dict]:
    """(K, P) decoded weights -> per material {'nan', 'negative', 'max_albedo',
    'non_physical'}; NaN/Inf weights skip the albedo estimate."""
    flat = np.asarray(flat, dtype=np.float32)
    finite = np.all(np.isfinite(flat), axis=-1)
    safe = np.where(finite[:, None], flat, 0.0)
    with np.errstate(all="ignore"):
        alb = directional_albedo(safe, ALBEDO_THETAS_DEG, hidden=hidden)  # (K, T, 3)
    out = []
    for k in range(len(flat)):
        a = alb[k]
        nan = (not finite[k]) or not np.all(np.isfinite(a))
        negative = bool(np.any(a < 0))
        max_albedo = float(np.nanmax(a)) if not nan else float("nan")
        over = (not nan) and max_albedo > 1 + ALBEDO_TOLERANCE
        out.append(
            {
                "nan": bool(nan),
                "negative": negative,
                "max_albedo": max_albedo,
                "albedo_over_1": bool(over),
                "non_physical": bool(nan or negative or over),
            }
        )
    return out
