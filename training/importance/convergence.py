"""Monte Carlo convergence of BRDF sampling strategies on NBRDFs (torch, batched, CPU).

K materials are rendered together: each shading point draws S directions per pass from a
method's sampler (its parameters broadcast per material), and the NBRDF gives f_r. The
estimate of a pixel after n samples is mean_k f_r(wi_k, wo) cos(theta_i) L(wi_k) / pdf(wi_k)
(directions below the horizon count as 0). Images are recorded at every power-of-two spp (a
progressive render: the 2n estimate reuses the first n samples), with the wall time spent.

Metrics per material against the reference (linear radiance, all channels of the masked
pixels): MAE, RMSE, MAPE = mean |x - r| / (r + 0.01), PSNR = 20 log10(max r / RMSE).
"""

from __future__ import annotations

import time
from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor

from training.conventions import directions_to_network_input
from training.importance.scenes import Scene
from training.model import batched_forward

MAPE_EPS = 0.01
"""added to the reference in the MAPE denominator"""


@dataclass
class Progressive:
    """One method's progressive render of K materials."""

    spp: list[int]
    images: list[Tensor]  # per level: (K, P, 3) linear radiance
    seconds: list[float]  # cumulative wall time at each level (all K materials together)


def _pass(scene: Scene, flat: Tensor, sampler, n: int, gen: torch.Generator) -> Tensor:
    """Sum over n samples per pixel of the estimator: (K, P, 3)."""
    k, p = flat.shape[0], scene.wo.shape[0]
    wo = scene.wo[None, :, None, :].expand(k, p, n, 3)
    u = torch.rand(k, p, n, 3, generator=gen)
    wi, pdf = sampler.sample(wo, u)
    up = (wi[..., 2] > 0) & (pdf > 0)
    x = directions_to_network_input(wi.reshape(k, -1, 3), wo.reshape(k, -1, 3))
    f = batched_forward(flat, x).reshape(k, p, n, 3)
    light = scene.incident(scene.position, scene.to_world(wi))
    weight = torch.where(up, wi[..., 2] / pdf.clamp(min=1e-30), torch.zeros_like(pdf))
    return (f * light * weight[..., None]).sum(-2)


def render_progressive(
    scene: Scene,
    flat: Tensor,
    sampler,
    levels: list[int],
    seed: int = 0,
    chunk_points: int = 600_000,
    progress: Callable[[int], None] | None = None,
) -> Progressive:
    """Render K materials (flat (K, 675)) with ``sampler`` up to max(levels) spp.

    ``sampler``: an object of ``training.importance.samplers`` whose parameters broadcast to
    (K, 1, 1). ``levels``: increasing spp counts at which the running estimate is recorded."""
    if sorted(set(levels)) != list(levels) or levels[0] < 1:
        raise ValueError(f"levels must be increasing positive integers, got {levels}")
    gen = torch.Generator().manual_seed(seed)
    k, p = flat.shape[0], scene.wo.shape[0]
    per_pass = max(1, chunk_points // max(1, k * p))
    total = torch.zeros(k, p, 3)
    done, images, seconds = 0, [], []
    elapsed = 0.0
    with torch.no_grad():
        # untimed warm-up pass (allocator, first-call overheads) with its own generator
        _pass(scene, flat, sampler, min(per_pass, 2), torch.Generator().manual_seed(seed + 7919))
        for level in levels:
            while done < level:
                n = min(per_pass, level - done)
                t0 = time.perf_counter()
                total += _pass(scene, flat, sampler, n, gen)
                elapsed += time.perf_counter() - t0
                done += n
                if progress is not None:
                    progress(n)
            images.append(total / done)
            seconds.append(elapsed)
    return Progressive(list(levels), images, seconds)


def metrics(image: Tensor, reference: Tensor) -> dict[str, Tensor]:
    """(K, P, 3) estimate and reference -> per-material MAE, RMSE, MAPE, PSNR (K,)."""
    err = image - reference
    mae = err.abs().mean((-2, -1))
    rmse = (err * err).mean((-2, -1)).sqrt()
    mape = (err.abs() / (reference.abs() + MAPE_EPS)).mean((-2, -1))
    peak = reference.amax((-2, -1)).clamp(min=1e-12)
    psnr = 20 * torch.log10(peak / rmse.clamp(min=1e-12))
    return {"mae": mae, "rmse": rmse, "mape": mape, "psnr": psnr}


def curves(run: Progressive, reference: Tensor) -> dict:
    """Per-level metrics: {'spp', 'seconds_per_material', metric: {'mean': [...], 'per_material':
    [[...]]}} (means over the K materials)."""
    k = reference.shape[0]
    out: dict = {"spp": run.spp, "seconds_per_material": [s / k for s in run.seconds]}
    per = [metrics(img, reference) for img in run.images]
    for name in ("mae", "rmse", "mape", "psnr"):
        values = torch.stack([m[name] for m in per])  # (levels, K)
        out[name] = {
            "mean": values.mean(1).tolist(),
            "per_material": values.T.tolist(),
        }
    return out


def interpolate_at_time(curve: dict, metric: str, seconds: float) -> float:
    """Mean metric of a curve at ``seconds`` per material (log-log interpolation)."""
    import numpy as np

    t = np.log(np.maximum(curve["seconds_per_material"], 1e-12))
    v = np.log(np.maximum(curve[metric]["mean"], 1e-30))
    return float(np.exp(np.interp(np.log(seconds), t, v)))
