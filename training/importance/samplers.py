"""Direction samplers with exact pdfs for BRDF importance sampling (torch, batched).

Frame and directions follow ``training.conventions``: local frame with n = +z, ``wo`` towards
the viewer (given, ``wo.z > 0``), ``wi`` towards the light (sampled). Pdfs are densities in
solid angle (1/sr) over the *whole sphere*: samples may land below the horizon, where the
BRDF is zero, so the estimator ``f cos / pdf`` stays unbiased.

Samplers
    ``UniformHemisphere``: pdf = 1 / (2 pi) for wi.z > 0.
    ``Cosine``: pdf = max(wi.z, 0) / pi.
    ``PhongMix(exponent n, weight w)``: w * Blinn-Phong half-vector lobe + (1 - w) * cosine.
        The half vector is drawn with p(h) = (n + 1) / (2 pi) cos^n(theta_h) and wi = reflect(wo,
        h). With h = normalize(wi + wo) the lobe's density is
        p(wi) = (n + 1) |h.z|^n / (2 pi * 4 |wo.h|)   (|wo.h| = |wi + wo| / 2),
        which integrates to 1 over the sphere (h and -h give the same wi, so the density is the
        push-forward of p(h) extended symmetrically to the lower hemisphere).
    ``GGXMix(alpha, weight w)``: w * GGX visible-normal lobe (Heitz 2018) + (1 - w) * cosine.
        p(wi) = D(h) / (2 (wo.z + sqrt(alpha^2 + (1 - alpha^2) wo.z^2)))  (= G1(wo) D(h) / (4 wo.z))
        for h = normalize(wi + wo) with h.z > 0, else 0;  D(h) = alpha^2 / (pi (h.z^2 (alpha^2 - 1)
        + 1)^2).
The mixture weight is clipped to [0, ``W_MAX``] so the cosine lobe always keeps at least
1 - W_MAX of the samples: the pdf is then > 0 for every wi with wi.z > 0 (grazing included)
and f cos / pdf <= pi f / (1 - W_MAX).

Parameters are tensors (or floats) broadcastable against ``wo.shape[:-1]``; ``u`` holds 3
uniforms per sample in [0, 1): u[..., 0] picks the lobe, u[..., 1:] drive it.
"""

from __future__ import annotations

import math

import torch
from torch import Tensor

W_MAX = 0.99
"""largest specular weight: the cosine lobe keeps >= 1 % of the samples (defensive mixture)"""
EXPONENT_RANGE = (0.0, 1.0e5)
"""Blinn-Phong sampling exponents accepted (clipped into this range)"""
ALPHA_RANGE = (1.0e-3, 1.0)
"""GGX roughness alpha accepted (clipped into this range)"""
INV_PI = 1.0 / math.pi


def _p(x: Tensor | float, like: Tensor) -> Tensor:
    return torch.as_tensor(x, dtype=like.dtype, device=like.device)


def _dot(a: Tensor, b: Tensor) -> Tensor:
    return (a * b).sum(-1)


def _reflect(w: Tensor, h: Tensor) -> Tensor:
    return 2.0 * _dot(w, h)[..., None] * h - w


def _half(wi: Tensor, wo: Tensor) -> tuple[Tensor, Tensor]:
    """h = normalize(wi + wo) (..., 3) and |wi + wo| (...); h = +z where wi = -wo."""
    s = wi + wo
    norm = s.norm(dim=-1)
    safe = norm.clamp(min=1e-12)[..., None]
    h = torch.where(norm[..., None] > 1e-12, s / safe, torch.zeros_like(s) + _p([0, 0, 1.0], s))
    return h, norm


def cosine_sample(u: Tensor) -> Tensor:
    """(..., 2) uniforms -> (..., 3) cosine-distributed directions about +z."""
    r = torch.sqrt(u[..., 0])
    phi = 2 * math.pi * u[..., 1]
    z = torch.sqrt((1 - u[..., 0]).clamp(min=0))
    return torch.stack([r * torch.cos(phi), r * torch.sin(phi), z], -1)


def cosine_pdf(wi: Tensor) -> Tensor:
    return wi[..., 2].clamp(min=0) * INV_PI


class UniformHemisphere:
    """Uniform directions on the upper hemisphere."""

    name = "uniform"

    def sample(self, wo: Tensor, u: Tensor) -> tuple[Tensor, Tensor]:
        """wo (..., 3), u (..., 3) -> wi (..., 3), pdf (...)."""
        z = u[..., 1]
        r = torch.sqrt((1 - z * z).clamp(min=0))
        phi = 2 * math.pi * u[..., 2]
        wi = torch.stack([r * torch.cos(phi), r * torch.sin(phi), z], -1)
        return wi, self.pdf(wi, wo)

    def pdf(self, wi: Tensor, wo: Tensor) -> Tensor:
        return (wi[..., 2] > 0).to(wi.dtype) / (2 * math.pi)


class Cosine:
    """Cosine-weighted directions about the normal."""

    name = "cosine"

    def sample(self, wo: Tensor, u: Tensor) -> tuple[Tensor, Tensor]:
        wi = cosine_sample(u[..., 1:])
        return wi, self.pdf(wi, wo)

    def pdf(self, wi: Tensor, wo: Tensor) -> Tensor:
        return cosine_pdf(wi)


class _Mixture:
    """w * lobe + (1 - w) * cosine; subclasses give ``_lobe_sample`` and ``_lobe_pdf``."""

    name = "mixture"

    def __init__(self, weight: Tensor | float):
        self.weight = weight

    def _w(self, like: Tensor) -> Tensor:
        return _p(self.weight, like).clamp(0.0, W_MAX)

    def sample(self, wo: Tensor, u: Tensor) -> tuple[Tensor, Tensor]:
        """wo (..., 3), u (..., 3) uniforms -> wi (..., 3), pdf (...) of the mixture."""
        w = self._w(wo)
        lobe = self._lobe_sample(wo, u[..., 1:])
        diffuse = cosine_sample(u[..., 1:])
        wi = torch.where((u[..., 0] < w)[..., None], lobe, diffuse)
        return wi, self.pdf(wi, wo)

    def pdf(self, wi: Tensor, wo: Tensor) -> Tensor:
        """wi, wo (..., 3) -> (...) mixture density in 1/sr."""
        w = self._w(wi)
        return w * self._lobe_pdf(wi, wo) + (1 - w) * cosine_pdf(wi)

    def lobe_pdf(self, wi: Tensor, wo: Tensor) -> Tensor:
        """Density of the specular lobe alone (1/sr)."""
        return self._lobe_pdf(wi, wo)

    def _lobe_sample(self, wo: Tensor, u: Tensor) -> Tensor:  # pragma: no cover - abstract
        raise NotImplementedError

    def _lobe_pdf(self, wi: Tensor, wo: Tensor) -> Tensor:  # pragma: no cover - abstract
        raise NotImplementedError


class PhongMix(_Mixture):
    """Blinn-Phong half-vector lobe of exponent ``exponent`` mixed with cosine by ``weight``."""

    name = "phong"

    def __init__(self, exponent: Tensor | float, weight: Tensor | float):
        super().__init__(weight)
        self.exponent = exponent

    def _n(self, like: Tensor) -> Tensor:
        return _p(self.exponent, like).clamp(*EXPONENT_RANGE)

    def _lobe_sample(self, wo: Tensor, u: Tensor) -> Tensor:
        n = self._n(wo)
        cos_t = u[..., 0].clamp(min=1e-30) ** (1.0 / (n + 1))
        sin_t = torch.sqrt((1 - cos_t * cos_t).clamp(min=0))
        phi = 2 * math.pi * u[..., 1]
        h = torch.stack([sin_t * torch.cos(phi), sin_t * torch.sin(phi), cos_t], -1)
        return _reflect(wo, h)

    def _lobe_pdf(self, wi: Tensor, wo: Tensor) -> Tensor:
        n = self._n(wi)
        h, norm = _half(wi, wo)
        hz = h[..., 2].abs().clamp(min=1e-30)
        dens = (n + 1) * torch.exp(n * torch.log(hz)) / (2 * math.pi)
        return torch.where(norm > 1e-12, dens / (2 * norm.clamp(min=1e-12)), torch.zeros_like(hz))


class GGXMix(_Mixture):
    """GGX visible-normal lobe of roughness ``alpha`` mixed with cosine by ``weight``."""

    name = "ggx"

    def __init__(self, alpha: Tensor | float, weight: Tensor | float):
        super().__init__(weight)
        self.alpha = alpha

    def _a(self, like: Tensor) -> Tensor:
        return _p(self.alpha, like).clamp(*ALPHA_RANGE)

    def _lobe_sample(self, wo: Tensor, u: Tensor) -> Tensor:
        a = self._a(wo)
        a_ = a.expand(wo.shape[:-1]) if a.dim() else a
        vh = torch.stack(
            [a_ * wo[..., 0], a_ * wo[..., 1], wo[..., 2].clamp(min=1e-7).expand(wo.shape[:-1])], -1
        )
        vh = vh / vh.norm(dim=-1, keepdim=True)
        lensq = vh[..., 0] ** 2 + vh[..., 1] ** 2
        inv = torch.rsqrt(lensq.clamp(min=1e-30))
        has = lensq > 1e-14
        t1 = torch.stack(
            [
                torch.where(has, -vh[..., 1] * inv, torch.ones_like(lensq)),
                torch.where(has, vh[..., 0] * inv, torch.zeros_like(lensq)),
                torch.zeros_like(lensq),
            ],
            -1,
        )
        t2 = torch.cross(vh, t1, dim=-1)
        r = torch.sqrt(u[..., 0])
        phi = 2 * math.pi * u[..., 1]
        p1, p2 = r * torch.cos(phi), r * torch.sin(phi)
        s = 0.5 * (1 + vh[..., 2])
        p2 = (1 - s) * torch.sqrt((1 - p1 * p1).clamp(min=0)) + s * p2
        p3 = torch.sqrt((1 - p1 * p1 - p2 * p2).clamp(min=0))
        nh = p1[..., None] * t1 + p2[..., None] * t2 + p3[..., None] * vh
        ne = torch.stack([a_ * nh[..., 0], a_ * nh[..., 1], nh[..., 2].clamp(min=0)], -1)
        ne = ne / ne.norm(dim=-1, keepdim=True).clamp(min=1e-30)
        return _reflect(wo, ne)

    def _lobe_pdf(self, wi: Tensor, wo: Tensor) -> Tensor:
        a2 = self._a(wi) ** 2
        h, norm = _half(wi, wo)
        hz = h[..., 2]
        d = a2 / (math.pi * (hz * hz * (a2 - 1) + 1) ** 2)
        woz = wo[..., 2].clamp(min=1e-7)
        dens = d / (2 * (woz + torch.sqrt(a2 + (1 - a2) * woz * woz)))
        return torch.where((hz > 0) & (norm > 1e-12), dens, torch.zeros_like(dens))


class Combined:
    """One-sample multiple importance sampling over several samplers (balance heuristic):
    pick sampler j with probability c_j, pdf = sum_j c_j p_j (an exact pdf again)."""

    name = "combined"

    def __init__(self, samplers: list, weights: list[float] | None = None):
        if not samplers:
            raise ValueError("Combined needs at least one sampler")
        c = weights or [1.0] * len(samplers)
        total = float(sum(c))
        self.samplers = samplers
        self.cdf = [sum(c[: j + 1]) / total for j in range(len(c))]
        self.c = [x / total for x in c]

    def sample(self, wo: Tensor, u: Tensor) -> tuple[Tensor, Tensor]:
        wi = None
        lo = 0.0
        for sampler, hi in zip(self.samplers, self.cdf):
            # rescale u0 inside the chosen interval so the sampler's own lobe choice stays uniform
            sel = (u[..., 0] >= lo) & (u[..., 0] < hi) if hi < 1 else u[..., 0] >= lo
            u_j = u.clone()
            u_j[..., 0] = ((u[..., 0] - lo) / max(hi - lo, 1e-12)).clamp(0, 1 - 1e-7)
            w_j = sampler.sample(wo, u_j)[0]
            wi = w_j if wi is None else torch.where(sel[..., None], w_j, wi)
            lo = hi
        return wi, self.pdf(wi, wo)

    def pdf(self, wi: Tensor, wo: Tensor) -> Tensor:
        return sum(c * s.pdf(wi, wo) for c, s in zip(self.c, self.samplers))


SAMPLERS = ("uniform", "cosine", "phong", "ggx")
"""sampler names accepted by ``make_sampler``"""


def make_sampler(model: str, params: dict | None = None):
    """A sampler by name; ``params``: phong {exponent, weight}, ggx {alpha, weight}."""
    params = params or {}
    if model == "uniform":
        return UniformHemisphere()
    if model == "cosine":
        return Cosine()
    if model == "phong":
        return PhongMix(params["exponent"], params["weight"])
    if model == "ggx":
        return GGXMix(params["alpha"], params["weight"])
    raise ValueError(f"unknown sampler {model!r}; expected one of {SAMPLERS}")
