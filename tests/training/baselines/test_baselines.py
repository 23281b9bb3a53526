"""Parametric baselines: fitted with Eq. 1, they recover their own analytic ground truth;
every start is recorded; the ABC and SGD forms behave like BRDFs."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from training.analytic import GGX
from training.baselines import BASELINES, fit_baseline
from training.fit.dataset import build_training_set
from training.fit.sampling import sample_directions


def test_ggx_baseline_recovers_ggx_parameters():
    truth = GGX(alpha=0.2, kd=(0.3, 0.2, 0.1), ks=0.5)
    train = build_training_set(truth, 20_000, seed=1)
    fitted, rep = fit_baseline("ggx", train, n=6_000, steps=120, lbfgs_steps=20)
    p = rep["params"]
    # stated tolerance: 3 % on alpha and every kd / ks channel
    assert abs(p["alpha"][0] - 0.2) < 0.006, p
    np.testing.assert_allclose(p["kd"], [0.3, 0.2, 0.1], rtol=0.03)
    np.testing.assert_allclose(p["ks"], [0.5] * 3, rtol=0.03)
    assert rep["loss"] < 1e-3 and len(rep["start_losses"]) == 3
    assert rep["memory_bytes"] == 4 * 7 and rep["failed_starts"] == 0
    wi, wo = sample_directions(1000, "hemisphere", seed=4)
    np.testing.assert_allclose(fitted.fr(wi, wo), truth.fr(wi, wo), rtol=0.05, atol=1e-4)


@pytest.mark.parametrize("name", ["abc", "sgd"])
def test_abc_and_sgd_are_finite_positive_and_fit(name):
    model = BASELINES[name]
    wi, wo = sample_directions(2000, "rusinkiewicz", seed=2)
    raw = model.raw_init(model.starts()[0])
    f = model.fr(torch.from_numpy(wi).float(), torch.from_numpy(wo).float(), raw)
    assert torch.isfinite(f).all() and (f >= 0).all()
    below = wi.copy()
    below[:, 2] *= -1
    f_below = model.fr(torch.from_numpy(below).float(), torch.from_numpy(wo).float(), raw)
    assert (f_below == 0).all()
    truth = GGX(alpha=0.15, kd=0.2, ks=0.6)
    train = build_training_set(truth, 10_000, seed=1)
    _, rep = fit_baseline(name, train, n=5_000, steps=80, lbfgs_steps=10)
    # a glossy microfacet material is within reach of both forms
    assert rep["loss"] < 0.05, rep["loss"]
    assert len(rep["start_losses"]) == len(model.starts())


def test_unknown_baseline():
    with pytest.raises(ValueError, match="unknown baseline"):
        fit_baseline("npf", build_training_set(GGX(), 100))
