"""Sphere renders of many models on one precomputed set of direction pairs.

Exactly the images of ``training.render.render_directional`` / ``render_environment`` (same
geometry, lights, environment and fixed cosine-weighted directions), but the (wi, wo) pairs of
every view and their network inputs are computed once per image size, so scoring a dozen
candidates of a material costs a dozen BRDF evaluations, not a dozen renders.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from training.brdf import BRDF
from training.conventions import directions_to_network_input
from training.weights import NetworkWeights


@dataclass
class _Size:
    geometry: Any
    wi: np.ndarray
    """(N, 3) float64 local directions towards the light, all views concatenated"""
    wo: np.ndarray
    """(N, 3) float64 local directions towards the viewer"""
    x: np.ndarray
    """(N, 6) float32 hd6 network input of (wi, wo)"""
    valid: np.ndarray
    """(N,) both above the horizon"""
    views: list[tuple[str, slice, np.ndarray, int]]
    """(view name, rows of the pairs, (n, 1|3) radiance weight, samples per pixel)"""


def _torch_eval(weights: NetworkWeights, x: np.ndarray) -> np.ndarray:
    """(N, 6) float32 -> (N, 3) f_r = max(expm1(raw), 0), the float32 MLP in torch."""
    with torch.no_grad():
        y = torch.from_numpy(x)
        for j, (w, b) in enumerate(weights.layers):
            y = torch.addmm(
                torch.from_numpy(b.astype(np.float32)), y, torch.from_numpy(w.T.astype(np.float32))
            )
            if j < len(weights.layers) - 1:
                y = torch.relu(y)
        return torch.clamp(torch.expm1(y), min=0).numpy()


class ViewSet:
    """Direction pairs of the views at each image size; ``render(model)`` -> images."""

    def __init__(self, pixels, light_thetas_deg, env_samples: int):
        from training.render import (
            _cosine_directions,
            environment_radiance,
            light_direction,
            sphere_geometry,
        )

        self.sizes: dict[int, _Size] = {}
        for px in pixels:
            g = sphere_geometry(int(px), torch.float64)
            z = torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
            wo1 = g.to_local(z)  # (P, 3)
            wis, wos, views, n = [], [], [], 0
            for t in light_thetas_deg:
                wi = g.to_local(light_direction(t, 0.0).to(torch.float64))
                cos = wi[:, 2].clamp(min=0) * (wi[:, 2] > 0)
                wis.append(wi), wos.append(wo1)
                views.append((f"dir_{t:g}", slice(n, n + len(wi)), cos[:, None].numpy(), 1))
                n += len(wi)
            p, m = g.normal.shape[0], env_samples
            local = _cosine_directions(p, m, torch.float64)
            frame = torch.stack([g.tangent, g.bitangent, g.normal], -2)
            l_env = environment_radiance(torch.einsum("pmi,pij->pmj", local, frame))
            wis.append(local.reshape(-1, 3))
            wos.append(wo1[:, None].expand(-1, m, -1).reshape(-1, 3))
            views.append(("env", slice(n, n + p * m), (l_env.reshape(-1, 3) * math.pi).numpy(), m))
            wi, wo = torch.cat(wis).numpy(), torch.cat(wos).numpy()
            x = directions_to_network_input(wi, wo).astype(np.float32)
            valid = (wi[:, 2] > 0) & (wo[:, 2] > 0)
            self.sizes[int(px)] = _Size(g, wi, wo, x, valid, views)

    def fr(self, model: BRDF, s: _Size) -> np.ndarray:
        """(N, 3) float64 f_r of ``model`` on the pairs of one size."""
        if isinstance(model, NetworkWeights) and not model.anisotropic:
            f = _torch_eval(model, s.x).astype(np.float64) * s.valid[:, None]
        else:
            f = np.asarray(model.fr(s.wi, s.wo), dtype=np.float64)
        return np.nan_to_num(f, nan=0.0, posinf=0.0, neginf=0.0)

    def render(self, model: BRDF) -> dict[int, dict[str, np.ndarray]]:
        """pixels -> view -> (px, px, 3) float64 linear radiance."""
        out = {}
        for px, s in self.sizes.items():
            f = self.fr(model, s)
            imgs = {}
            for name, rows, w, m in s.views:
                v = f[rows] * w
                if m > 1:
                    v = v.reshape(-1, m, 3).mean(1)
                imgs[name] = s.geometry.scatter(torch.from_numpy(v)).numpy()
            out[px] = imgs
        return out
