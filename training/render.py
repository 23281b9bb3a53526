"""Differentiable sphere renders in torch: the autoencoder's image loss and the evaluation
renderer share this one implementation.

Image frame
    Orthographic camera on +z looking down -z at a unit sphere that fills the square image.
    Pixel (row i, column j) of a size x size image has image-plane coordinates
    x = (j + 0.5) / size * 2 - 1 (left to right), y = 1 - (i + 0.5) / size * 2 (top to bottom);
    inside the disc x^2 + y^2 < 1 the normal is n = (x, y, sqrt(1 - x^2 - y^2)) and the view
    direction is +z for every pixel. Outside the disc the image is black (0).
Shading frame per pixel
    normal n; tangent t = normalize(X - (X.n) n) with X = world +x (world +y where n is
    within 1e-6 of +-x); bitangent b = n x t. World directions map to local ones by
    (w.t, w.b, w.n) (``training.conventions``: n = +z).
Light
    One directional light of unit irradiance from direction
    l = (sin theta_l cos phi_l, sin theta_l sin phi_l, cos theta_l) (theta_l from +z towards +x,
    phi_l about z). Linear radiance L = f_r(wi, wo) max(n.l, 0) * exposure.
Environment
    ``environment_radiance``: a procedural sky (blue gradient, a warm sun lobe, dark ground),
    integrated per pixel with a fixed, seeded set of cosine-weighted directions about n, so
    renders are deterministic: L = pi * mean_k f_r(w_k, wo) L_env(w_k).
Tone mapping
    ``tonemap_gamma``: max(L, 1e-12) ^ (1/2.2) (the autoencoder loss, unclamped above);
    ``to_display``: clip(L, 0, 1) ^ (1/2.2) (images shown to people and the server's PNGs).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import torch
from torch import Tensor

FrFn = Callable[[Tensor, Tensor], Tensor]
"""(wi (N, 3), wo (N, 3)) local frame -> (..., N, 3) f_r, linear RGB (e.g. K materials)"""


@dataclass
class SphereGeometry:
    size: int
    mask: Tensor  # (size, size) bool
    normal: Tensor  # (P, 3) world normals of the P pixels inside the disc
    tangent: Tensor  # (P, 3)
    bitangent: Tensor  # (P, 3)

    def to_local(self, w: Tensor) -> Tensor:
        """World directions (P, 3) or (3,) -> local (P, 3)."""
        w = w.expand_as(self.normal) if w.dim() == 1 else w
        return torch.stack(
            [(w * self.tangent).sum(-1), (w * self.bitangent).sum(-1), (w * self.normal).sum(-1)],
            -1,
        )

    def scatter(self, values: Tensor) -> Tensor:
        """(..., P, C) pixel values -> (..., size, size, C) image, black outside the disc."""
        shape = (*values.shape[:-2], self.size * self.size, values.shape[-1])
        out = values.new_zeros(shape)
        out[..., self.mask.reshape(-1), :] = values
        return out.reshape(*values.shape[:-2], self.size, self.size, values.shape[-1])


def sphere_geometry(size: int = 64, dtype: torch.dtype = torch.float32) -> SphereGeometry:
    c = (torch.arange(size, dtype=torch.float64) + 0.5) / size * 2 - 1
    y, x = torch.meshgrid(-c, c, indexing="ij")  # row i -> y = 1 - (i + 0.5) / size * 2
    r2 = x * x + y * y
    mask = r2 < 1
    n = torch.stack([x[mask], y[mask], torch.sqrt(1 - r2[mask])], -1)
    ref = torch.zeros_like(n)
    ref[:, 0] = 1
    near_x = n[:, 0].abs() > 1 - 1e-6
    ref[near_x] = torch.tensor([0.0, 1.0, 0.0], dtype=n.dtype)
    t = ref - (ref * n).sum(-1, keepdim=True) * n
    t = t / t.norm(dim=-1, keepdim=True)
    b = torch.cross(n, t, dim=-1)
    return SphereGeometry(size, mask, n.to(dtype), t.to(dtype), b.to(dtype))


def light_direction(theta_deg: float = 45.0, phi_deg: float = 0.0) -> Tensor:
    th, ph = math.radians(theta_deg), math.radians(phi_deg)
    return torch.tensor([math.sin(th) * math.cos(ph), math.sin(th) * math.sin(ph), math.cos(th)])


def render_directional(
    fr: FrFn,
    geometry: SphereGeometry,
    light_theta_deg: float = 45.0,
    light_phi_deg: float = 0.0,
    exposure: float = 1.0,
) -> Tensor:
    """Linear radiance image (..., size, size, 3) under one directional light."""
    dtype = geometry.normal.dtype
    l_world = light_direction(light_theta_deg, light_phi_deg).to(dtype)
    wi = geometry.to_local(l_world)  # (P, 3)
    wo = geometry.to_local(torch.tensor([0.0, 0.0, 1.0], dtype=dtype))
    cos_i = wi[:, 2].clamp(min=0)
    lit = cos_i > 0
    values = fr(wi, wo) * (cos_i * lit)[:, None] * exposure  # (..., P, 3)
    return geometry.scatter(values)


def environment_radiance(w: Tensor) -> Tensor:
    """Procedural environment, world directions (..., 3) -> (..., 3) linear radiance."""
    z = w[..., 2]
    sky = torch.stack([0.25 + 0.15 * z, 0.35 + 0.2 * z, 0.55 + 0.35 * z], -1).clamp(min=0)
    ground = torch.tensor([0.12, 0.10, 0.08], dtype=w.dtype).expand_as(w)
    up = (w[..., 1:2] >= 0).to(w.dtype)  # world +y is "up" in the image
    base = up * sky + (1 - up) * ground
    sun_dir = torch.tensor([0.5, 0.6, 0.62], dtype=w.dtype)
    sun_dir = sun_dir / sun_dir.norm()
    cos_sun = (w * sun_dir).sum(-1).clamp(min=0)
    sun = (cos_sun**64)[..., None] * torch.tensor([12.0, 11.0, 9.0], dtype=w.dtype)
    return base + sun


def _cosine_directions(n_pixels: int, n_samples: int, dtype: torch.dtype) -> Tensor:
    """Fixed cosine-weighted directions about +z, (P, M, 3): a Fibonacci spiral, rotated and
    shifted per pixel by a seeded generator (so highlights are noise, not a dot pattern)."""
    gen = torch.Generator().manual_seed(1234)
    shift = torch.rand(n_pixels, 1, generator=gen, dtype=torch.float64)
    rot = torch.rand(n_pixels, 1, generator=gen, dtype=torch.float64) * 2 * math.pi
    k = torch.arange(n_samples, dtype=torch.float64)[None] + 0.5
    u = torch.remainder(k / n_samples + shift, 1.0)
    phi = k * math.pi * (3 - math.sqrt(5)) + rot
    r = torch.sqrt(u)
    return torch.stack([r * torch.cos(phi), r * torch.sin(phi), torch.sqrt(1 - u)], -1).to(dtype)


def render_environment(fr: FrFn, geometry: SphereGeometry, n_samples: int = 256) -> Tensor:
    """Linear radiance image (..., size, size, 3) under the procedural environment."""
    dtype = geometry.normal.dtype
    p = geometry.normal.shape[0]
    local = _cosine_directions(p, n_samples, dtype)  # (P, M, 3) about the local normal
    wi_local = local.reshape(-1, 3)  # (P*M, 3)
    frame = torch.stack([geometry.tangent, geometry.bitangent, geometry.normal], -2)  # (P,3,3)
    wi_world = torch.einsum("pmi,pij->pmj", local, frame)
    l_env = environment_radiance(wi_world).reshape(-1, 3)  # (P*M, 3)
    wo_local = geometry.to_local(torch.tensor([0.0, 0.0, 1.0], dtype=dtype))
    wo = wo_local[:, None].expand(-1, n_samples, -1).reshape(-1, 3)
    values = fr(wi_local, wo) * l_env * math.pi  # (..., P*M, 3)
    values = values.reshape(*values.shape[:-2], p, n_samples, 3).mean(-2)
    return geometry.scatter(values)


def tonemap_gamma(radiance: Tensor, gamma: float = 2.2) -> Tensor:
    """Autoencoder loss tone map: max(L, 1e-12) ^ (1 / gamma)."""
    return radiance.clamp(min=1e-12) ** (1.0 / gamma)


def to_display(radiance: Tensor, gamma: float = 2.2) -> Tensor:
    """Display tone map: clip(L, 0, 1) ^ (1 / gamma)."""
    return radiance.clamp(0.0, 1.0) ** (1.0 / gamma)


def nbrdf_fr(flat: Tensor, hidden: tuple[int, ...] = (21, 21), anisotropic: bool = False) -> FrFn:
    """FrFn of K NBRDFs given as (K, P) flat weights: returns (K, N, 3)."""
    from training.conventions import directions_to_network_input
    from training.model import batched_forward

    def fr(wi: Tensor, wo: Tensor) -> Tensor:
        x = directions_to_network_input(wi, wo, anisotropic).to(flat.dtype)
        valid = ((wi[:, 2] > 0) & (wo[:, 2] > 0)).to(flat.dtype)
        return batched_forward(flat, x, hidden) * valid[:, None]

    return fr
