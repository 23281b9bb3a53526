"""Data-driven microfacet baseline of Dupuy et al. 2015, "Extracting Microfacet-based BRDF
Parameters from Arbitrary Materials with Power Iterations" (EGSR 2015).

Model (conventions of ``training.conventions``: n = +z, wi to the light, f_r without cosine)::

    f(wi, wo) = kd / pi + F(theta_d) D(theta_h) G2(wi, wo) / (4 cos_i cos_o)

* D: isotropic, nonparametric NDF, ``n_bins`` (default 90) values at theta_j = (pi/2) u_j^2,
  u_j = j / (n_bins - 1) (dense near the normal, for sharp lobes), linear in u between nodes,
  normalised so that the integral of D(m) cos theta_m over the hemisphere is 1 (units 1/sr).
* G1 and G2 are derived from D, not stored: projected area a(k) = integral of max(0, k.m) D(m)
  dm, Smith G1(k) = cos theta_k / a(k), Lambda = 1 / G1 - 1, and G2 = the height-direction
  correlated Smith form 1 / (1 + max(Li, Lo) + lambda(phi) min(Li, Lo)), lambda(phi) =
  4.41 phi / (4.41 phi + 1), phi = azimuth between wi and wo (Ginneken et al. 1998 via Heitz
  2014). It gives G2(k, k) = G1(k), the back-scattering assumption of the extraction.
* F: per RGB channel, tabulated at ``n_fresnel`` (default 16) theta_d nodes uniform on
  [0, pi/2], linear in between; it also carries the specular colour and scale.
* kd: rgb Lambert albedo.

Fit (``fit_dupuy``):
1. The retro-reflective slice f(k, k) is read from the BRDF at the D nodes (mean of four
   azimuths; its Rec. 709 luminance is used, as in the paper's code).
2. Back-scattering gives f_s(k, k) = F(0) D(k) / (4 cos theta_k a(k)), i.e. D = K D / F(0)
   with the kernel K(k, m) = 4 cos theta_k f_s(k, k) max(0, k.m) (the projected-area
   integrand; the azimuth of m is integrated in closed form). D is the dominant eigenvector of
   K, found by power iteration from D = 1; the eigenvalue estimates F(0) (luminance).
3. With D (hence G2) fixed, kd and the F table enter linearly: they are fitted to the training
   pairs by bounded (>= 0) linear least squares on the residual of the paper's Eq. 1 linearised
   (weights cos_i / (1 + f cos_i)), then 3 IRLS reweightings towards its L1 form.
4. The Lambert part is removed from the slice before step 2: f_s = max(f - l, 0). The diffuse
   luminance l is unknown there, so steps 2-3 run for l on a grid of 9 values in [0, min of the
   slice up to 75 degrees] (the "starts"), then 6 golden-section steps around the best; the
   l with the lowest Eq. 1 loss on the training pairs wins (its kd is the one of step 3).

Simplifications w.r.t. the paper: isotropic only (their anisotropic 2D NDF is not done); the
angle-space kernel with trapezoid quadrature instead of their slope-space (P22) tables; the
Fresnel table is fitted by least squares over all training pairs, not by their per-theta_d
averaged ratio at phi_d = pi/2, and it is not bounded by 1 (it holds the specular scale); the
diffuse term and the search of step 4 are ours (the paper extracts D from the full slice);
no fitted GGX/Beckmann translation and no importance sampling (not needed for evaluation).

Memory: 4 bytes per stored float, n_bins + 3 n_fresnel + 3 floats (90 + 48 + 3 = 141 floats,
564 bytes by default); the a(theta) table for G is recomputed from D on load.
"""

from __future__ import annotations

import math
import time
from dataclasses import dataclass, field
from typing import Any

import numpy as np

from training.baselines.pairs import pair_subset
from training.brdf import BRDF
from training.conventions import half_diff_vectors, spherical_to_vector
from training.loss import eq1_error, eq1_residual

HALF_PI = math.pi / 2
LUMA = np.array([0.2126, 0.7152, 0.0722])
"""Rec. 709 luminance weights for the slice used by the power iteration"""
_A_TABLE = 257
"""resolution of the derived projected-area table a(theta), uniform in theta"""


def ndf_nodes(n_bins: int) -> np.ndarray:
    """(n_bins,) theta_h nodes of the D table, radians: (pi/2) (j / (n_bins - 1))^2."""
    _check_bins(n_bins)
    u = np.linspace(0.0, 1.0, n_bins)
    return HALF_PI * u * u


def _check_bins(n_bins: int) -> None:
    if not isinstance(n_bins, int | np.integer) or not 8 <= n_bins <= 1024:
        raise ValueError(f"n_bins must be an integer in 8..1024, got {n_bins!r}")


def _fine_quadrature(n_bins: int, refine: int = 8) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Quadrature of the interpolated D: ``refine`` trapezoid steps per node interval in u.

    Returns theta (F,), d theta weights (F,) and the (F, n_bins) matrix interpolating node
    values (linear in u) onto theta, so integral g(theta) D(theta) d theta = g w @ P @ D."""
    u = np.linspace(0.0, 1.0, (n_bins - 1) * refine + 1)
    w = np.full(len(u), u[1] - u[0]) * math.pi * u  # d theta = pi u du
    w[0] *= 0.5
    w[-1] *= 0.5
    x = u * (n_bins - 1)
    j = np.clip(np.floor(x).astype(int), 0, n_bins - 2)
    t = x - j
    interp = np.zeros((len(u), n_bins))
    interp[np.arange(len(u)), j] = 1.0 - t
    interp[np.arange(len(u)), j + 1] = t
    return HALF_PI * u * u, w, interp


def _azimuthal_projection(theta_k: np.ndarray, theta_m: np.ndarray) -> np.ndarray:
    """integral over phi of max(0, k.m) for k, m at inclinations theta_k (K, 1), theta_m (M,).

    With a = cos_k cos_m, b = sin_k sin_m >= 0: 2 pi a if a >= b, 0 if a <= -b, else
    2 (a p + b sin p) with p = arccos(-a / b). Returns (K, M).
    """
    a = np.cos(theta_k) * np.cos(theta_m)
    b = np.sin(theta_k) * np.sin(theta_m)
    ratio = np.clip(-a / np.maximum(b, 1e-300), -1.0, 1.0)
    p = np.arccos(ratio)
    partial = 2.0 * (a * p + b * np.sin(p))
    return np.where(a >= b, 2.0 * math.pi * a, np.where(a <= -b, 0.0, partial))


def _area_matrix(theta_k: np.ndarray, n_bins: int) -> np.ndarray:
    """(K, n_bins) M with a(theta_k) = M @ D for D on the nodes (quadrature included)."""
    tf, wf, interp = _fine_quadrature(n_bins)
    proj = _azimuthal_projection(np.asarray(theta_k, dtype=np.float64)[:, None], tf)
    return (proj * (np.sin(tf) * wf)) @ interp


def normalise_ndf(d: np.ndarray) -> np.ndarray:
    """(n_bins,) D on the nodes scaled so that integral D cos theta_h d omega = 1 (1/sr)."""
    d = np.asarray(d, dtype=np.float64)
    tf, wf, interp = _fine_quadrature(len(d))
    total = 2 * math.pi * float((wf * np.sin(tf) * np.cos(tf)) @ (interp @ d))
    if not (np.isfinite(total) and total > 0):
        raise ValueError("the NDF has no positive mass to normalise")
    return d / total


def extract_ndf(
    f_retro: np.ndarray, iterations: int = 200, tol: float = 1e-10
) -> tuple[np.ndarray, float, int]:
    """NDF from the retro-reflective slice by power iteration.

    ``f_retro``: (n_bins,) specular f_r(k, k) (1/sr, no cosine) at theta_k = ``ndf_nodes``.
    Returns (D (n_bins,) normalised, eigenvalue = F(0) estimate, iterations used).
    ValueError for a wrong shape, NaN/Inf, negative values or an all-zero slice.
    """
    if iterations < 1:
        raise ValueError(f"iterations must be >= 1, got {iterations}")
    f = np.asarray(f_retro, dtype=np.float64)
    if f.ndim != 1:
        raise ValueError(f"f_retro must have shape (n_bins,), got {f.shape}")
    _check_bins(len(f))
    if not np.isfinite(f).all():
        raise ValueError("f_retro contains NaN or Inf")
    if (f < 0).any():
        raise ValueError("f_retro has negative values")
    if not (f > 0).any():
        raise ValueError("f_retro is zero everywhere: no back-scattering to extract an NDF from")
    n = len(f)
    t = ndf_nodes(n)
    kernel = (4.0 * np.cos(t) * f)[:, None] * _area_matrix(t, n)
    d, used = np.ones(n), 0
    while used < iterations:
        used += 1
        nxt = kernel @ d
        nxt = nxt / np.max(nxt)  # > 0: f > 0 somewhere and every k sees m = n
        done = np.max(np.abs(nxt - d)) < tol
        d = nxt
        if done:
            break
    d = normalise_ndf(d)
    j = int(np.argmax(d))
    lam = float(kernel[j] @ d / d[j])  # K D = F(0) D
    return d, lam, used


def retro_slice(brdf: BRDF, n_bins: int = 90, azimuths: int = 4) -> np.ndarray:
    """(n_bins, 3) f_r(k, k) of ``brdf`` at theta_k = ``ndf_nodes``, mean over ``azimuths``.

    The last node (theta = pi/2) is taken as 0. ValueError on NaN/Inf or negative values.
    """
    t = ndf_nodes(n_bins)[:-1]
    phi = np.arange(azimuths) * (2 * math.pi / azimuths)
    tt, pp = np.meshgrid(t, phi, indexing="ij")
    k = spherical_to_vector(tt.ravel(), pp.ravel())
    f = np.asarray(brdf.fr(k, k), dtype=np.float64).reshape(len(t), azimuths, 3)
    if not np.isfinite(f).all():
        raise ValueError("the BRDF's retro-reflective slice contains NaN or Inf")
    if (f < 0).any():
        raise ValueError("the BRDF's retro-reflective slice has negative values")
    return np.concatenate([f.mean(1), np.zeros((1, 3))])


@dataclass
class DupuyBRDF:
    """Fitted model: D (n_bins,), F (n_fresnel, 3), kd (3,); ``fr`` of the BRDF protocol."""

    d: np.ndarray
    fresnel: np.ndarray
    kd: np.ndarray
    name: str = "dupuy"
    anisotropic: bool = False
    _area: np.ndarray = field(init=False, repr=False)

    def __post_init__(self) -> None:
        self.d = np.asarray(self.d, dtype=np.float64)
        self.fresnel = np.asarray(self.fresnel, dtype=np.float64)
        self.kd = np.asarray(self.kd, dtype=np.float64).reshape(3)
        if self.d.ndim != 1:
            raise ValueError(f"d must have shape (n_bins,), got {self.d.shape}")
        _check_bins(len(self.d))
        if self.fresnel.ndim != 2 or self.fresnel.shape[1] != 3 or len(self.fresnel) < 2:
            raise ValueError(f"fresnel must have shape (>= 2, 3), got {self.fresnel.shape}")
        for key in ("d", "fresnel", "kd"):
            v = getattr(self, key)
            if not np.isfinite(v).all() or (v < 0).any():
                raise ValueError(f"{key} must be finite and >= 0")
        grid = np.linspace(0.0, HALF_PI, _A_TABLE)
        # a(theta) >= cos(theta) holds for any normalised D; quadrature error may break it
        self._area = np.maximum(_area_matrix(grid, len(self.d)) @ self.d, np.cos(grid))

    @property
    def n_floats(self) -> int:
        return self.d.size + self.fresnel.size + self.kd.size

    def params(self) -> dict[str, list]:
        return {"d": self.d.tolist(), "fresnel": self.fresnel.tolist(), "kd": self.kd.tolist()}

    def ndf(self, theta_h: np.ndarray) -> np.ndarray:
        """D at theta_h (...) radians -> (...) 1/sr; 0 beyond pi/2."""
        th = np.asarray(theta_h, dtype=np.float64)
        u = np.sqrt(np.clip(th, 0.0, HALF_PI) / HALF_PI)
        out = np.interp(u, np.linspace(0.0, 1.0, len(self.d)), self.d)
        return np.where(th <= HALF_PI, out, 0.0)

    def projected_area(self, cos_theta: np.ndarray) -> np.ndarray:
        """a(k) for directions with cos theta_k (...) in [0, 1] -> (...), >= cos theta_k."""
        th = np.arccos(np.clip(cos_theta, 0.0, 1.0))
        return np.interp(th, np.linspace(0.0, HALF_PI, _A_TABLE), self._area)

    def fresnel_at(self, cos_d: np.ndarray) -> np.ndarray:
        """(...) cos theta_d -> (..., 3) tabulated F."""
        td = np.arccos(np.clip(cos_d, 0.0, 1.0))
        nodes = np.linspace(0.0, HALF_PI, len(self.fresnel))
        return np.stack([np.interp(td, nodes, self.fresnel[:, c]) for c in range(3)], -1)

    def specular_shape(self, wi: np.ndarray, wo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(D G2 / (4 cos_i cos_o) (N,), cos theta_d (N,)) for (N, 3) directions; 0 below."""
        wi = np.asarray(wi, dtype=np.float64)
        wo = np.asarray(wo, dtype=np.float64)
        h, d = half_diff_vectors(wi, wo)
        ci = np.clip(wi[..., 2], 0.0, 1.0)
        co = np.clip(wo[..., 2], 0.0, 1.0)
        # c_i c_o Lambda_i = c_o (a_i - c_i), so G2 / (c_i c_o) = 1 / (c_i c_o + max + l min)
        ti = co * (self.projected_area(ci) - ci)
        to = ci * (self.projected_area(co) - co)
        dphi = np.abs(np.arctan2(wi[..., 1], wi[..., 0]) - np.arctan2(wo[..., 1], wo[..., 0]))
        dphi = np.minimum(dphi, 2 * math.pi - dphi)
        lam = 4.41 * dphi / (4.41 * dphi + 1.0)
        den = ci * co + np.maximum(ti, to) + lam * np.minimum(ti, to)
        ok = (wi[..., 2] > 0) & (wo[..., 2] > 0) & (den > 1e-12)
        s = self.ndf(np.arccos(np.clip(h[..., 2], -1.0, 1.0))) / (4.0 * np.where(ok, den, 1.0))
        return np.where(ok, s, 0.0), d[..., 2]

    def fr(self, wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
        """(N, 3), (N, 3) -> (N, 3) linear RGB f_r, no cosine; 0 below the horizon."""
        wi = np.asarray(wi, dtype=np.float64)
        wo = np.asarray(wo, dtype=np.float64)
        s, cos_d = self.specular_shape(wi, wo)
        f = self.kd / math.pi + s[..., None] * self.fresnel_at(cos_d)
        up = ((wi[..., 2] > 0) & (wo[..., 2] > 0))[..., None]
        return np.where(up, f, 0.0)


def _hat_basis(cos_d: np.ndarray, n: int) -> np.ndarray:
    """(N, n) linear-interpolation weights of theta_d on n uniform nodes in [0, pi/2]."""
    x = np.arccos(np.clip(cos_d, 0.0, 1.0)) / HALF_PI * (n - 1)
    j = np.clip(np.floor(x).astype(int), 0, n - 2)
    t = x - j
    out = np.zeros((len(x), n))
    rows = np.arange(len(x))
    out[rows, j] = 1.0 - t
    out[rows, j + 1] = t
    return out


def _nnls_normal(a: np.ndarray, y: np.ndarray) -> np.ndarray:
    """argmin ||a x - y||, x >= 0, through the (k, k) normal equations (Cholesky + NNLS)."""
    from scipy.optimize import nnls

    ata, aty = a.T @ a, a.T @ y
    ata += np.eye(len(ata)) * (1e-12 * np.trace(ata) + 1e-300)
    r = np.linalg.cholesky(ata).T  # ata = r^T r
    return nnls(r, np.linalg.solve(r.T, aty), maxiter=50 * len(ata))[0]


def _fit_linear(
    s: np.ndarray, basis: np.ndarray, cos: np.ndarray, f: np.ndarray, irls: int = 3
) -> tuple[np.ndarray, np.ndarray]:
    """kd (3,) and F (n_fresnel, 3) >= 0 minimising the linearised Eq. 1 (then IRLS to L1).

    ``s`` (N,) = D G2 / (4 cos_i cos_o), ``basis`` (N, n_fresnel) theta_d weights, ``cos``
    (N,) cos_i, ``f`` (N, 3) measured f_r. F nodes no pair constrains copy their neighbour."""
    a = np.concatenate([np.full((len(s), 1), 1.0 / math.pi), basis * s[:, None]], 1)
    used = (basis * s[:, None]).sum(0) > 0
    kd, fres = np.zeros(3), np.zeros((basis.shape[1], 3))
    for c in range(3):
        w = cos / (1.0 + f[:, c] * cos)  # d log(1 + f cos) / d f
        row = w.copy()
        for _ in range(irls + 1):
            sol = _nnls_normal(a * row[:, None], f[:, c] * row)
            r = eq1_error(a @ sol, f[:, c], cos)
            row = w / np.sqrt(np.maximum(r, 1e-4))
        kd[c], fres[:, c] = sol[0], sol[1:]
    if used.any() and not used.all():
        near = np.nonzero(used)[0]
        pick = near[np.abs(np.arange(len(used))[:, None] - near[None]).argmin(1)]
        fres = fres[pick]
    return kd, fres


def _eq1(model: DupuyBRDF, wi: np.ndarray, wo: np.ndarray, cos: np.ndarray, target) -> float:
    return float(np.mean(eq1_residual(model.fr(wi, wo), cos[:, None], target)))


def fit_dupuy(
    brdf: BRDF,
    train: Any,
    n: int = 20_000,
    n_bins: int = 90,
    n_fresnel: int = 16,
    grid: int = 9,
    refine: int = 6,
    seed: int = 0,
) -> tuple[DupuyBRDF, dict]:
    """Fit the Dupuy et al. 2015 model: D from ``brdf``'s retro-reflective slice, then kd and F
    on (a seeded subset of ``n`` pairs of) the ``training.fit.dataset.TrainingSet`` ``train``.

    The diffuse luminance removed from the slice is searched on ``grid`` values in [0, min of
    the slice up to 75 degrees], then ``refine`` golden-section steps around the best.
    Returns the model and a report like ``fit_baseline``'s (loss = Eq. 1 on the subset)."""
    _check_bins(n_bins)
    if not isinstance(n_fresnel, int | np.integer) or not 2 <= n_fresnel <= 256:
        raise ValueError(f"n_fresnel must be an integer in 2..256, got {n_fresnel!r}")
    if grid < 2 or refine < 0:
        raise ValueError(f"grid must be >= 2 and refine >= 0, got {grid}, {refine}")
    t0 = time.perf_counter()
    wi, wo, cos, target = pair_subset(train, n, seed)
    f = np.expm1(target) / cos[:, None]
    retro = retro_slice(brdf, n_bins) @ LUMA
    top = float(np.min(retro[ndf_nodes(n_bins) <= math.radians(75)]))
    cache: dict[float, tuple] = {}

    def attempt(level: float) -> float:
        spec = np.maximum(retro - level, 0.0)
        if not (spec > 0).any():
            spec = retro
        d, lam, iters = extract_ndf(spec)
        s, cos_d = DupuyBRDF(d, np.ones((n_fresnel, 3)), np.zeros(3)).specular_shape(wi, wo)
        kd, fres = _fit_linear(s, _hat_basis(cos_d, n_fresnel), cos, f)
        model = DupuyBRDF(d, fres, kd)
        cache[level] = (_eq1(model, wi, wo, cos, target), model, lam, iters)
        return cache[level][0]

    levels = list(np.linspace(0.0, max(top, 0.0), grid))
    coarse = [attempt(v) for v in levels]
    j = int(np.argmin(coarse))
    lo, hi = levels[max(j - 1, 0)], levels[min(j + 1, grid - 1)]
    ratio = (math.sqrt(5) - 1) / 2
    for _ in range(refine):  # golden section on [lo, hi]
        a, b = hi - ratio * (hi - lo), lo + ratio * (hi - lo)
        if attempt(a) < attempt(b):
            hi = b
        else:
            lo = a
    level = min(cache, key=lambda v: cache[v][0])
    loss, model, lam, iters = cache[level]
    report = {
        "model": "dupuy",
        "cite": "Dupuy et al. 2015",
        "n_params": model.n_floats,
        "memory_bytes": 4 * model.n_floats,
        "loss": loss,
        "start_losses": coarse,
        "start_spread": (max(coarse) - min(coarse)) / max(min(coarse), 1e-12),
        "failed_starts": 0,
        "diffuse_luminance_removed": level,
        "eigenvalue_f0_luminance": lam,
        "power_iterations": iters,
        "params": model.params(),
        "seconds": round(time.perf_counter() - t0, 2),
    }
    return model, report
