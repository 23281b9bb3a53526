"""Samplers: pdfs integrate to 1, histograms match pdfs (chi-square), pdfs valid at grazing."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch
from scipy import stats

from training.conventions import spherical_to_vector
from training.importance.samplers import Cosine, GGXMix, PhongMix, UniformHemisphere

SAMPLERS = {
    "uniform": lambda: UniformHemisphere(),
    "cosine": lambda: Cosine(),
    "phong-broad": lambda: PhongMix(5.0, 0.7),
    "phong-sharp": lambda: PhongMix(300.0, 0.9),
    "ggx-rough": lambda: GGXMix(0.5, 0.6),
    "ggx-smooth": lambda: GGXMix(0.08, 0.9),
}
VIEWS_DEG = (0.0, 35.0, 70.0, 85.0)


def _wo(theta_deg: float, n: int = 1) -> torch.Tensor:
    t = torch.tensor(math.radians(theta_deg), dtype=torch.float64)
    return spherical_to_vector(t, torch.tensor(0.3, dtype=torch.float64)).expand(n, 3)


def _sphere_stratified(n_theta: int, n_phi: int) -> tuple[torch.Tensor, float]:
    """Midpoints of an equal-area (cos theta, phi) grid over the sphere and the cell area."""
    z = (torch.arange(n_theta, dtype=torch.float64) + 0.5) / n_theta * 2 - 1
    phi = (torch.arange(n_phi, dtype=torch.float64) + 0.5) / n_phi * 2 * math.pi
    zz, pp = torch.meshgrid(z, phi, indexing="ij")
    r = torch.sqrt(1 - zz * zz)
    w = torch.stack([r * torch.cos(pp), r * torch.sin(pp), zz], -1)
    return w, 4 * math.pi / (n_theta * n_phi)


@pytest.mark.parametrize("name", sorted(SAMPLERS))
@pytest.mark.parametrize("theta_o", VIEWS_DEG)
def test_pdf_integrates_to_one(name, theta_o):
    sampler = SAMPLERS[name]()
    gen = torch.Generator().manual_seed(1)
    # Monte Carlo over the sphere with a stratified jittered grid (exact for smooth pdfs)
    w, area = _sphere_stratified(512, 1024)
    jitter = torch.rand(w.shape[:-1] + (2,), generator=gen, dtype=torch.float64) - 0.5
    z = (w[..., 2] + jitter[..., 0] * 2 / 512).clamp(-1, 1)
    phi = torch.atan2(w[..., 1], w[..., 0]) + jitter[..., 1] * 2 * math.pi / 1024
    r = torch.sqrt(1 - z * z)
    w = torch.stack([r * torch.cos(phi), r * torch.sin(phi), z], -1).reshape(-1, 3)
    pdf = sampler.pdf(w, _wo(theta_o, len(w)))
    total = float(pdf.sum() * area)
    # grazing views put an integrable 1/|wi + wo| peak at wi = -wo: 2 % tolerance
    assert total == pytest.approx(1.0, abs=0.02), f"{name} at {theta_o} deg integrates to {total}"


def _chi2_pvalue(sampler, theta_o: float, n_samples: int = 200_000, bins=(24, 48)) -> float:
    """Mitsuba-style chi-square test on a (cos theta, phi) histogram over the sphere."""
    gen = torch.Generator().manual_seed(7)
    u = torch.rand(n_samples, 3, generator=gen, dtype=torch.float64)
    wi, pdf = sampler.sample(_wo(theta_o, n_samples), u)
    assert torch.isfinite(wi).all() and torch.isfinite(pdf).all()
    assert torch.allclose(wi.norm(dim=-1), torch.ones(n_samples, dtype=torch.float64), atol=1e-9)
    nz, nphi = bins
    zi = ((wi[:, 2] + 1) / 2 * nz).long().clamp(0, nz - 1)
    phi = torch.remainder(torch.atan2(wi[:, 1], wi[:, 0]), 2 * math.pi)
    pi_ = (phi / (2 * math.pi) * nphi).long().clamp(0, nphi - 1)
    observed = torch.bincount(zi * nphi + pi_, minlength=nz * nphi).double().numpy()
    # expected counts: the pdf integrated over each bin with 16 x 16 sub-cells
    sub = 16
    w, area = _sphere_stratified(nz * sub, nphi * sub)
    flat = w.reshape(-1, 3)
    dens = sampler.pdf(flat, _wo(theta_o, len(flat))).reshape(w.shape[:-1])
    expected = (dens.reshape(nz, sub, nphi, sub).sum((1, 3)) * area * n_samples).numpy().ravel()
    # pool cells with small expectation (as Mitsuba's chi2 test does)
    order = np.argsort(expected)
    small = order[np.cumsum(expected[order]) < 5 * 4]
    small = np.union1d(small, np.nonzero(expected < 5)[0])
    keep = np.setdiff1d(np.arange(len(expected)), small)
    obs = np.append(observed[keep], observed[small].sum())
    exp = np.append(expected[keep], expected[small].sum())
    if observed[small].sum() > max(25.0, 5 * expected[small].sum() + 25):
        return 0.0  # samples where the pdf says (almost) none can be
    exp = exp * obs.sum() / exp.sum()
    chi2 = float(((obs - exp) ** 2 / np.maximum(exp, 1e-12)).sum())
    return float(stats.chi2.sf(chi2, len(obs) - 1))


@pytest.mark.parametrize("name", sorted(SAMPLERS))
@pytest.mark.parametrize("theta_o", (0.0, 45.0, 75.0))
def test_chi_square_goodness_of_fit(name, theta_o):
    # 18 tests: Sidak-corrected significance 0.01 overall
    alpha = 1 - (1 - 0.01) ** (1 / 18)
    p = _chi2_pvalue(SAMPLERS[name](), theta_o)
    assert p > alpha, f"{name} at {theta_o} deg: chi-square p-value {p:.2e}"


def test_chi_square_detects_a_wrong_pdf():
    """The test has power: a sampler whose pdf is off by a slightly different exponent fails."""

    class Wrong(PhongMix):
        def pdf(self, wi, wo):
            return PhongMix(40.0, 0.8).pdf(wi, wo)

    assert _chi2_pvalue(Wrong(30.0, 0.8), 45.0) < 1e-6


@pytest.mark.parametrize("name", sorted(SAMPLERS))
@pytest.mark.parametrize("dtype", (torch.float32, torch.float64))
def test_pdf_positive_and_finite_for_valid_directions(name, dtype):
    sampler = SAMPLERS[name]()
    grazing = [math.pi / 2 - 1e-4, math.pi / 2 - 1e-6]
    th = torch.tensor([0.0, 1e-4, 0.3, 1.0, 1.4, *grazing], dtype=dtype)
    ph = torch.linspace(-math.pi, math.pi, 9, dtype=dtype)
    ti, pi_, to, po = torch.meshgrid(th, ph, th, ph, indexing="ij")
    wi = spherical_to_vector(ti.reshape(-1), pi_.reshape(-1))
    wo = spherical_to_vector(to.reshape(-1), po.reshape(-1))
    valid = wi[:, 2] > 0
    pdf = sampler.pdf(wi, wo)
    assert torch.isfinite(pdf).all()
    assert (pdf[valid] > 0).all(), f"{name}: zero pdf for {int((pdf[valid] <= 0).sum())} directions"
    u = torch.rand(len(wo), 3, generator=torch.Generator().manual_seed(3), dtype=dtype)
    wi_s, pdf_s = sampler.sample(wo, u)
    assert torch.isfinite(wi_s).all() and torch.isfinite(pdf_s).all()
    up = wi_s[:, 2] > 0
    assert (pdf_s[up] > 0).all()


def test_batched_parameters_broadcast():
    """Per-material parameters (K, 1) broadcast against directions (K, N, 3)."""
    k, n = 3, 1000
    exps = torch.tensor([[2.0], [50.0], [800.0]], dtype=torch.float64)
    weights = torch.tensor([[0.2], [0.5], [0.95]], dtype=torch.float64)
    wo = _wo(40.0, k * n).reshape(k, n, 3)
    u = torch.rand(k, n, 3, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    wi, pdf = PhongMix(exps, weights).sample(wo, u)
    for j in range(k):
        single = PhongMix(float(exps[j]), float(weights[j])).pdf(wi[j], wo[j])
        assert torch.allclose(pdf[j], single)
    wi, pdf = GGXMix(torch.tensor([[0.05], [0.3], [0.9]]).double(), weights).sample(wo, u)
    assert wi.shape == (k, n, 3) and pdf.shape == (k, n)
