"""Dupuy et al. 2015 baseline: the power iteration recovers a known GGX NDF from its
retro-reflective slice, D is normalised, the model stays finite at grazing angles, the full
fit recovers a GGX + Lambert material, and bad input raises a clear ValueError."""

from __future__ import annotations

import math

import numpy as np
import pytest

from training.analytic import GGX, ggx_d
from training.baselines.dupuy import (
    LUMA,
    DupuyBRDF,
    extract_ndf,
    fit_dupuy,
    ndf_nodes,
    normalise_ndf,
    retro_slice,
)
from training.conventions import spherical_to_vector
from training.fit.dataset import build_training_set
from training.fit.sampling import sample_directions


def _ggx_nodes(alpha: float, n_bins: int = 90) -> tuple[np.ndarray, np.ndarray]:
    t = ndf_nodes(n_bins)
    return t, ggx_d(spherical_to_vector(t, np.zeros_like(t)), alpha)


def _integral_d_cos(model: DupuyBRDF) -> float:
    th = np.linspace(0.0, math.pi / 2, 400_001)
    return float(np.trapezoid(model.ndf(th) * np.cos(th) * np.sin(th), th) * 2 * math.pi)


@pytest.mark.parametrize("alpha", [0.05, 0.2, 0.5])
def test_power_iteration_recovers_ggx_from_its_backscattering(alpha):
    # the slice the method assumes: f(k, k) = F0 D(k) G1(k) / (4 cos^2), G1 = 1 / (1 + Lambda)
    t, d_true = _ggx_nodes(alpha)
    c = np.cos(t)
    lam = (np.sqrt(1 + alpha**2 * np.tan(t[:-1]) ** 2) - 1) / 2
    f = np.zeros_like(t)
    f[:-1] = 0.7 * d_true[:-1] / (4 * c[:-1] ** 2 * (1 + lam))
    d, f0, iters = extract_ndf(f)
    keep = d_true > 1e-3 * d_true[0]
    keep[-1] = False
    # stated tolerance: 1.5 % where D > 1e-3 D(0); F(0) (the eigenvalue) within 1 %
    np.testing.assert_allclose(d[keep], d_true[keep], rtol=0.015)
    assert abs(f0 - 0.7) < 0.007 and iters < 200


def test_recovers_ggx_ndf_from_the_analytic_ggx_brdf():
    # analytic GGX uses the height-correlated G2(k, k) = 1 / (1 + 2 Lambda), not G1(k): the
    # recovered D is exact near the normal and drifts towards grazing (3 % up to 60 degrees)
    alpha = 0.2
    t, d_true = _ggx_nodes(alpha)
    d, f0, _ = extract_ndf(retro_slice(GGX(alpha=alpha, kd=0.0, ks=0.8), 90) @ LUMA)
    near = t <= math.radians(60)
    np.testing.assert_allclose(d[near], d_true[near], rtol=0.03)
    assert abs(f0 - 0.8) < 0.01


@pytest.mark.parametrize("alpha", [0.01, 0.1, 0.6])
def test_ndf_is_normalised(alpha):
    _, d_true = _ggx_nodes(alpha)
    model = DupuyBRDF(normalise_ndf(d_true), np.ones((16, 3)), np.zeros(3))
    assert abs(_integral_d_cos(model) - 1) < 1e-3
    # and so is an extracted one; its projected area at normal incidence is 1 too
    d, _, _ = extract_ndf(retro_slice(GGX(alpha=alpha, kd=0.1, ks=0.5), 90) @ LUMA)
    model = DupuyBRDF(d, np.ones((16, 3)), np.zeros(3))
    assert abs(_integral_d_cos(model) - 1) < 1e-3
    assert abs(float(model.projected_area(np.array(1.0))) - 1) < 1e-3
    c = np.linspace(0, 1, 50)
    assert (model.projected_area(c) >= c).all()


def test_no_nan_at_grazing_angles():
    _, d_true = _ggx_nodes(0.05)
    model = DupuyBRDF(normalise_ndf(d_true), np.full((16, 3), 0.5), np.full(3, 0.2))
    th = np.radians([0.0, 45.0, 89.0, 89.9, 89.999, 90.0])
    theta_i, theta_o = (a.ravel() for a in np.meshgrid(th, th))
    for dphi in (0.0, 0.5 * math.pi, math.pi):
        wi = spherical_to_vector(theta_i, np.zeros_like(theta_i))
        wo = spherical_to_vector(theta_o, np.full_like(theta_o, dphi))
        f = model.fr(wi, wo)
        assert f.shape == (len(wi), 3) and np.isfinite(f).all() and (f >= 0).all()
        assert np.isfinite(f * wi[:, 2:3]).all()
    wi, wo = sample_directions(500, "hemisphere", seed=3)
    below = wi * np.array([1.0, 1.0, -1.0])
    assert (model.fr(below, wo) == 0).all()


def test_fit_recovers_ggx_plus_lambert():
    truth = GGX(alpha=0.15, kd=(0.3, 0.2, 0.1), ks=0.5)
    train = build_training_set(truth, 12_000, seed=1)
    model, rep = fit_dupuy(truth, train, n=6_000)
    # stated tolerance: kd within 3 %, F(0) within 3 %, f_r within 3 % at the median pair
    np.testing.assert_allclose(model.kd, [0.3, 0.2, 0.1], rtol=0.03)
    np.testing.assert_allclose(model.fresnel[0], [0.5] * 3, rtol=0.03)
    wi, wo = sample_directions(2000, "hemisphere", seed=4)
    rel = np.abs(model.fr(wi, wo) / truth.fr(wi, wo) - 1)
    assert np.median(rel) < 0.03, np.median(rel)
    assert rep["loss"] < 2e-3 and rep["memory_bytes"] == 4 * (90 + 3 * 16 + 3)
    assert len(rep["start_losses"]) == 9 and np.isfinite(rep["start_losses"]).all()


def test_bad_input_raises_value_error():
    f = np.ones(90)
    with pytest.raises(ValueError, match="NaN"):
        extract_ndf(np.where(np.arange(90) == 3, np.nan, f))
    with pytest.raises(ValueError, match="negative"):
        extract_ndf(-f)
    with pytest.raises(ValueError, match="zero everywhere"):
        extract_ndf(np.zeros(90))
    with pytest.raises(ValueError, match="shape"):
        extract_ndf(np.ones((90, 3)))
    with pytest.raises(ValueError, match="n_bins"):
        extract_ndf(np.ones(4))
    with pytest.raises(ValueError, match="n_bins"):
        ndf_nodes(2)
    with pytest.raises(ValueError, match="finite"):
        DupuyBRDF(-np.ones(90), np.ones((16, 3)), np.zeros(3))
    with pytest.raises(ValueError, match="fresnel"):
        DupuyBRDF(np.ones(90), np.ones(16), np.zeros(3))
    train = build_training_set(GGX(), 200, seed=0)
    with pytest.raises(ValueError, match="n_fresnel"):
        fit_dupuy(GGX(), train, n_fresnel=1)


def test_bench_rejects_unknown_methods(tmp_path):
    from benchmarks.fitting import accuracy as bench_accuracy
    from training.evaluate import ProtocolConfig
    from training.fit.config import FitConfig

    with pytest.raises(ValueError, match="unknown method"):
        bench_accuracy.run(
            [],
            tmp_path,
            tmp_path / "x.json",
            ["dupuy", "no-such-model"],
            FitConfig(),
            ProtocolConfig(),
        )
