"""Fitted sampling parameters ("labels") of each material: the Blinn-Phong (exponent, weight)
and GGX (alpha, weight) mixtures that minimise the variance of the estimator f cos / pdf.

Objective (per material, per model, parameters theta)
    J(theta) = mean over views v of  Var_p[g_v / p_theta] / I_v^2,
    g_v(wi) = Y(f_r(wi, wo_v)) cos(theta_i), I_v = integral of g_v,
where Y is the Rec. 709 luminance of the NBRDF's linear RGB and the views wo_v have the
inclinations ``LabelConfig.views_deg`` (phi_o = 0; the materials are isotropic). J is the
relative variance of a one-sample estimate of the reflected radiance under uniform white
lighting, averaged over views. The second moment is estimated on a fixed, seeded set of
directions per view drawn from a defensive proposal q (cosine + Blinn-Phong lobes of exponents
``proposal_exponents``, equal weights): E[(g/p)^2] ~ mean_j g_j^2 / (p(x_j) q(x_j)). The set
is fixed, so J is a deterministic, smooth function of theta: a log-spaced grid search followed
by Nelder-Mead from the ``starts`` best grid cells (several starts) finds its minimum.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass

import numpy as np
import torch
from torch import Tensor

from training.importance.samplers import ALPHA_RANGE, W_MAX, Cosine, GGXMix, PhongMix

LUMINANCE = (0.2126, 0.7152, 0.0722)
"""Rec. 709 luminance weights of linear RGB"""


@dataclass
class LabelConfig:
    """Settings of the label fit (stored with the table)."""

    views_deg: tuple[float, ...] = (0.0, 15.0, 30.0, 45.0, 60.0, 70.0, 80.0)
    """view inclinations theta_o (degrees) the variance is averaged over"""
    n_dirs: int = 4096
    """proposal directions per view"""
    proposal_exponents: tuple[float, ...] = (1.0, 8.0, 64.0, 512.0, 4096.0, 32768.0)
    """Blinn-Phong exponents of the proposal lobes (plus one cosine lobe)"""
    exponent_bounds: tuple[float, float] = (1.0, 20000.0)
    """search range of the Blinn-Phong exponent"""
    alpha_bounds: tuple[float, float] = (0.005, 1.0)
    """search range of the GGX alpha"""
    weight_bounds: tuple[float, float] = (0.0, W_MAX)
    """search range of the specular weight"""
    grid: tuple[int, int] = (32, 16)
    """grid cells (shape parameter, weight) of the global search"""
    starts: int = 3
    """local refinements started from the best distinct grid cells"""
    seed: int = 0
    """seed of the fixed proposal directions"""

    def to_dict(self) -> dict:
        return asdict(self)


@dataclass
class ViewSet:
    """Fixed directions of the objective for K materials: V views x M directions."""

    wo: Tensor  # (V, 1, 3) float64
    wi: Tensor  # (V, M, 3) float64
    q: Tensor  # (V, M) proposal density
    g: Tensor  # (K, V, M) luminance f cos


def proposal_directions(cfg: LabelConfig) -> tuple[Tensor, Tensor, Tensor]:
    """(wo (V, 1, 3), wi (V, M, 3), q (V, M)) from the seeded defensive proposal."""
    gen = torch.Generator().manual_seed(cfg.seed)
    th = torch.tensor(np.radians(cfg.views_deg), dtype=torch.float64)
    wo = torch.stack([torch.sin(th), torch.zeros_like(th), torch.cos(th)], -1)[:, None]
    lobes = [Cosine()] + [PhongMix(n, W_MAX) for n in cfg.proposal_exponents]
    m, v = cfg.n_dirs, len(cfg.views_deg)
    u = torch.rand(v, m, 3, generator=gen, dtype=torch.float64)
    which = torch.arange(m) % len(lobes)
    wi = torch.zeros(v, m, 3, dtype=torch.float64)
    for j, lobe in enumerate(lobes):
        sel = which == j
        uj = u[:, sel].clone()
        uj[..., 0] = 0.0  # always the lobe (PhongMix picks its lobe when u0 < weight)
        wi[:, sel] = lobe.sample(wo.expand(v, int(sel.sum()), 3), uj)[0]
    wob = wo.expand_as(wi)
    q = sum(_pure_pdf(lobe, wi, wob) for lobe in lobes) / len(lobes)
    return wo, wi, q


def _pure_pdf(lobe, wi: Tensor, wo: Tensor) -> Tensor:
    return lobe.pdf(wi, wo) if isinstance(lobe, Cosine) else lobe.lobe_pdf(wi, wo)


def integrand(flat: np.ndarray, wo: Tensor, wi: Tensor, chunk: int = 32) -> Tensor:
    """Luminance f cos (K, V, M) of K flat NBRDFs (K, 675) at the fixed directions."""
    from training.render import nbrdf_fr

    v, m, _ = wi.shape
    wi_f = wi.reshape(-1, 3).float()
    wo_f = wo.expand_as(wi).reshape(-1, 3).float()
    lum = torch.tensor(LUMINANCE)
    out = []
    with torch.no_grad():
        for s in range(0, len(flat), chunk):
            fr = nbrdf_fr(torch.from_numpy(np.asarray(flat[s : s + chunk], dtype=np.float32)))
            f = fr(wi_f, wo_f)  # (k, V*M, 3)
            out.append(((f * lum).sum(-1) * wi_f[:, 2].clamp(min=0)).double().reshape(-1, v, m))
    return torch.cat(out, 0)


def build_viewset(flat: np.ndarray, cfg: LabelConfig) -> ViewSet:
    wo, wi, q = proposal_directions(cfg)
    return ViewSet(wo, wi, q, integrand(flat, wo, wi))


def relative_variance(g: Tensor, q: Tensor, p: Tensor) -> Tensor:
    """Mean-over-views relative variance of g/p. g (..., V, M), q (V, M), p (..., V, M) -> (...)."""
    mean = (g / q).mean(-1)
    second = (g * g / (p.clamp(min=1e-300) * q)).mean(-1)
    ok = mean > 1e-10
    rv = torch.where(ok, second / mean.clamp(min=1e-10) ** 2 - 1, torch.zeros_like(mean))
    return rv.sum(-1) / ok.sum(-1).clamp(min=1)


class FastPdf:
    """Mixture pdfs at a ViewSet's fixed directions from precomputed half vectors (same formulas
    as ``samplers.PhongMix`` / ``samplers.GGXMix``; checked against them in the tests)."""

    def __init__(self, vs: ViewSet):
        s = vs.wi + vs.wo
        norm = s.norm(dim=-1).clamp(min=1e-12)
        hz = s[..., 2] / norm
        self.log_hz = torch.log(hz.abs().clamp(min=1e-30))
        self.inv_2norm = 1 / (2 * norm)
        self.hz2 = hz * hz
        self.hz_pos = (hz > 0).double()
        self.woz = vs.wo[..., 2].clamp(min=1e-7)  # (V, 1)
        self.cos = vs.wi[..., 2].clamp(min=0) / math.pi

    def lobe(self, model: str, shape: Tensor) -> Tensor:
        """shape (S,) -> lobe pdf (S, V, M)."""
        s = shape[:, None, None]
        if model == "phong":
            return (s + 1) * torch.exp(s * self.log_hz) / (2 * math.pi) * self.inv_2norm
        a2 = (s * s).clamp(min=1e-12)
        d = a2 / (math.pi * (self.hz2 * (a2 - 1) + 1) ** 2)
        return self.hz_pos * d / (2 * (self.woz + torch.sqrt(a2 + (1 - a2) * self.woz**2)))

    def mixture(self, model: str, shape: Tensor, weight: Tensor) -> Tensor:
        """shape (S,), weight (W,) -> pdf (S, W, V, M)."""
        lobe = self.lobe(model, shape)[:, None]
        w = weight.clamp(0, W_MAX)[None, :, None, None]
        return w * lobe + (1 - w) * self.cos


def model_pdf(model: str, shape: Tensor, weight: Tensor, vs: ViewSet) -> Tensor:
    """Mixture pdf at the fixed directions through the samplers; shape/weight (...) ->
    (..., V, M). Slow reference of ``FastPdf``."""
    s, w = shape[..., None, None], weight[..., None, None]
    wo = vs.wo.expand_as(vs.wi)
    sampler = PhongMix(s, w) if model == "phong" else GGXMix(s, w)
    return sampler.pdf(vs.wi, wo)


def objective(model: str, shape: Tensor, weight: Tensor, g: Tensor, vs: ViewSet) -> Tensor:
    """J for one material's g (V, M) at parameters (...) -> (...) (reference path)."""
    return relative_variance(g, vs.q, model_pdf(model, shape, weight, vs))


def baseline_objective(name: str, g: Tensor, vs: ViewSet) -> float:
    """J of the uniform or cosine sampler for one material."""
    wo = vs.wo.expand_as(vs.wi)
    if name == "cosine":
        p = Cosine().pdf(vs.wi, wo)
    else:
        p = (vs.wi[..., 2] > 0).double() / (2 * math.pi)
    return float(relative_variance(g, vs.q, p))


def fit_one(model: str, g: Tensor, vs: ViewSet, cfg: LabelConfig, fast: FastPdf) -> dict:
    """Fit (shape, weight) of ``model`` for one material's g (V, M) -> label dict."""
    from scipy.optimize import minimize

    lo, hi = cfg.exponent_bounds if model == "phong" else cfg.alpha_bounds
    wlo, whi = cfg.weight_bounds
    shapes = torch.logspace(math.log10(lo), math.log10(hi), cfg.grid[0], dtype=torch.float64)
    weights = torch.linspace(wlo, whi, cfg.grid[1], dtype=torch.float64)
    mean = (g / vs.q).mean(-1)  # (V,)
    ok = mean > 1e-10
    a = g * g / vs.q  # (V, M)

    def j_of(shape: Tensor, weight: Tensor) -> Tensor:  # (S,), (W,) -> (S, W)
        second = (a / fast.mixture(model, shape, weight).clamp(min=1e-300)).mean(-1)
        rv = second / mean.clamp(min=1e-10) ** 2 - 1
        return (rv * ok).sum(-1) / ok.sum().clamp(min=1)

    table = torch.cat([j_of(shapes[i : i + 8], weights) for i in range(0, len(shapes), 8)])
    table = torch.nan_to_num(table, nan=float("inf"))
    order = torch.argsort(table.reshape(-1))
    seeds: list[tuple[int, int]] = []
    for idx in order.tolist():
        i, j = divmod(idx, cfg.grid[1])
        if all(abs(i - p) > 2 or abs(j - q) > 2 for p, q in seeds):
            seeds.append((i, j))
        if len(seeds) >= cfg.starts:
            break

    def to_params(x: np.ndarray) -> tuple[float, float]:
        return float(np.clip(10 ** x[0], lo, hi)), float(np.clip(x[1], wlo, whi))

    def fun(x: np.ndarray) -> float:
        s_, w_ = to_params(x)
        val = float(j_of(torch.tensor([s_]).double(), torch.tensor([w_]).double())[0, 0])
        return val if math.isfinite(val) else 1e30

    best = None
    for i, j in seeds:
        x0 = np.array([math.log10(float(shapes[i])), float(weights[j])])
        res = minimize(fun, x0, method="Nelder-Mead", options={"xatol": 1e-3, "fatol": 1e-6})
        if best is None or res.fun < best[1]:
            best = (res.x, float(res.fun))
    s_, w_ = to_params(best[0])
    key = "exponent" if model == "phong" else "alpha"
    return {key: s_, "weight": w_, "objective": best[1], "grid_best": float(table.min())}


def fit_labels(flat: np.ndarray, names: list[str], cfg: LabelConfig, progress=None) -> dict:
    """Labels of K materials (flat (K, 675)) -> {name: {"phong": ..., "ggx": ..., ...}}."""
    if len(flat) != len(names):
        raise ValueError(f"{len(flat)} weight rows for {len(names)} names")
    vs = build_viewset(flat, cfg)
    fast = FastPdf(vs)
    out = {}
    for k, name in enumerate(names):
        g = vs.g[k]
        if not torch.isfinite(g).all():
            raise ValueError(f"material {name!r}: its NBRDF gives non-finite values")
        out[name] = {
            "phong": fit_one("phong", g, vs, cfg, fast),
            "ggx": fit_one("ggx", g, vs, cfg, fast),
            "cosine_objective": baseline_objective("cosine", g, vs),
            "uniform_objective": baseline_objective("uniform", g, vs),
        }
        if progress is not None:
            progress.update(1)
    return out


def clamp_params(model: str, params: dict) -> dict:
    """Parameters clipped into the accepted ranges (documented in ``samplers``)."""
    if model == "phong":
        return {
            "exponent": float(np.clip(params["exponent"], 0.0, 1e5)),
            "weight": float(np.clip(params["weight"], 0.0, W_MAX)),
        }
    return {
        "alpha": float(np.clip(params["alpha"], *ALPHA_RANGE)),
        "weight": float(np.clip(params["weight"], 0.0, W_MAX)),
    }
