"""Parametric baselines for Table 1, as differentiable torch functions of raw (unconstrained)
parameters. Each model: ``names`` of its physical parameters, ``n_params`` (floats stored =
memory / 4), ``starts`` (physical initial values, several per model) and
``fr(wi, wo, p) -> (N, 3)`` with ``p`` the physical parameter dict.

All share a Lambert term kd/pi (rgb) and, except Blinn-Phong, a Schlick Fresnel with rgb F0
(``ks``). Conventions of ``training.conventions`` (f_r without cosine, n = +z).

ggx / blinn-phong / cook-torrance: ``training.analytic`` (one roughness, kd, ks).
abc (Low et al. 2012, microfacet form): D(h) = A / (1 + B (1 - cos theta_h))^C with rgb
    A folded into ks, V-cavity shadowing G = min(1, 2 cos_h cos_i / cos_d, 2 cos_h cos_o / cos_d),
    f = kd/pi + ks_rgb D F(cos_d) G / (4 cos_i cos_o), F = Schlick(f0) normalised to 1 at normal
    incidence, so ks carries the colour and f0 the Fresnel shape.
sgd (Bagher et al. 2012, shifted gamma distribution): P22(x) = exp(-(a^2 + x) / a) / (a^2 + x)^p,
    x = tan^2 theta_h, D = P22(x) / cos^4 theta_h (amplitude folded into ks, rgb), Smith-style
    shadowing with the GGX Lambda at roughness a as a stand-in for their fitted G, and the
    same Fresnel and lobe form as abc. A simplified SGD: the distribution is theirs, the
    shadowing and Fresnel terms are not (documented in docs/evaluation.md).
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import Any

import torch
from torch import Tensor

from training import analytic

PI = math.pi


def _geo(wi: Tensor, wo: Tensor):
    h = analytic._half(wi, wo)
    ci, co = wi[..., 2].clamp(1e-6, 1), wo[..., 2].clamp(1e-6, 1)
    ch = h[..., 2].clamp(1e-6, 1)
    cd = (wi * h).sum(-1).clamp(1e-6, 1)
    return ci, co, ch, cd


def _fresnel_shape(cd: Tensor, f0: Tensor) -> Tensor:
    """Schlick Fresnel divided by its value at normal incidence: 1 at cd = 1, (N, 1)."""
    return (1 + (1 / f0 - 1) * (1 - cd) ** 5)[..., None]


def _mask(wi: Tensor, wo: Tensor, f: Tensor) -> Tensor:
    ok = ((wi[..., 2] > 0) & (wo[..., 2] > 0))[..., None]
    return torch.where(ok, f, torch.zeros_like(f))


def abc_fr(wi: Tensor, wo: Tensor, p: dict) -> Tensor:
    ci, co, ch, cd = _geo(wi, wo)
    d = 1.0 / (1 + p["B"] * (1 - ch)) ** p["C"]
    g = torch.minimum(torch.ones_like(ch), torch.minimum(2 * ch * ci / cd, 2 * ch * co / cd))
    spec = (d * g / (4 * ci * co))[..., None] * _fresnel_shape(cd, p["f0"]) * p["ks"]
    return _mask(wi, wo, p["kd"] / PI + spec)


def sgd_fr(wi: Tensor, wo: Tensor, p: dict) -> Tensor:
    ci, co, ch, cd = _geo(wi, wo)
    a, pw = p["a"], p["p"]
    x = (1 - ch * ch) / (ch * ch)
    d = torch.exp(-(a * a + x) / a) / (a * a + x) ** pw / ch**4
    d = d / (torch.exp(-a) / (a * a) ** pw)  # 1 at theta_h = 0, amplitude in ks

    def lam(c: Tensor) -> Tensor:
        t2 = (1 - c * c) / (c * c)
        return (torch.sqrt(1 + a * a * t2) - 1) / 2

    g = 1 / (1 + lam(ci) + lam(co))
    spec = (d * g / (4 * ci * co))[..., None] * _fresnel_shape(cd, p["f0"]) * p["ks"]
    return _mask(wi, wo, p["kd"] / PI + spec)


def _sig(x: Tensor) -> Tensor:
    return torch.sigmoid(x)


def _inv_sig(v: float) -> float:
    v = min(max(v, 1e-4), 1 - 1e-4)
    return math.log(v / (1 - v))


def _sp(x: Tensor) -> Tensor:
    return torch.nn.functional.softplus(x)


def _inv_sp(v: float) -> float:
    return math.log(math.expm1(max(v, 1e-6)))


@dataclass
class Baseline:
    name: str
    fn: Any
    """fr(wi, wo, physical dict) -> (N, 3)"""
    scalars: dict[str, tuple[str, list[float]]]
    """scalar parameter -> (transform 'sig' | 'sp' | 'exp', start values)"""
    rgb: dict[str, tuple[str, float]] = field(default_factory=dict)
    """rgb parameter -> (transform, start value)"""
    cite: str = ""

    @property
    def n_params(self) -> int:
        return len(self.scalars) + 3 * len(self.rgb)

    def starts(self) -> list[dict[str, float]]:
        """The multi-start grid: every combination of the scalar start values."""
        import itertools

        keys = list(self.scalars)
        combos = itertools.product(*(self.scalars[k][1] for k in keys))
        return [dict(zip(keys, c)) for c in combos]

    def raw_init(self, start: dict[str, float]) -> dict[str, Tensor]:
        inv = {"sig": _inv_sig, "sp": _inv_sp, "exp": math.log}
        raw = {k: torch.tensor([inv[self.scalars[k][0]](v)]) for k, v in start.items()}
        for k, (tr, v) in self.rgb.items():
            raw[k] = torch.full((3,), inv[tr](v))
        return raw

    def physical(self, raw: dict[str, Tensor]) -> dict[str, Tensor]:
        fwd = {"sig": _sig, "sp": _sp, "exp": torch.exp}
        tr = {
            **{k: v[0] for k, v in self.scalars.items()},
            **{k: v[0] for k, v in self.rgb.items()},
        }
        return {k: fwd[tr[k]](v) for k, v in raw.items()}

    def fr(self, wi: Tensor, wo: Tensor, raw: dict[str, Tensor]) -> Tensor:
        return self.fn(wi, wo, self.physical(raw))


def _analytic(fn):
    def f(wi, wo, p):
        rough = p.get("alpha", p.get("m", p.get("n")))
        return fn(wi, wo, rough, p["kd"], p["ks"])

    return f


BASELINES: dict[str, Baseline] = {
    "ggx": Baseline(
        "ggx",
        _analytic(analytic.ggx_fr),
        {"alpha": ("sp", [0.02, 0.1, 0.4])},
        {"kd": ("sig", 0.2), "ks": ("sig", 0.1)},
        "Walter et al. 2007",
    ),
    "blinn-phong": Baseline(
        "blinn-phong",
        _analytic(analytic.blinn_phong_fr),
        {"n": ("exp", [5.0, 100.0, 3000.0])},
        {"kd": ("sig", 0.2), "ks": ("sp", 0.2)},
        "Blinn 1977",
    ),
    "cook-torrance": Baseline(
        "cook-torrance",
        _analytic(analytic.cook_torrance_fr),
        {"m": ("sp", [0.02, 0.1, 0.4])},
        {"kd": ("sig", 0.2), "ks": ("sig", 0.1)},
        "Cook & Torrance 1982",
    ),
    "abc": Baseline(
        "abc",
        abc_fr,
        {"B": ("exp", [10.0, 300.0, 1e4]), "C": ("sp", [1.0]), "f0": ("sig", [0.1])},
        {"kd": ("sig", 0.2), "ks": ("sp", 1.0)},
        "Low et al. 2012",
    ),
    "sgd": Baseline(
        "sgd",
        sgd_fr,
        {"a": ("sp", [0.01, 0.1, 0.5]), "p": ("sig", [0.7]), "f0": ("sig", [0.1])},
        {"kd": ("sig", 0.2), "ks": ("sp", 1.0)},
        "Bagher et al. 2012",
    ),
}
