"""NPF baseline (Bagher et al. 2016 factors): the Gauss-Newton fit recovers GGX + Lambert and a
pure Lambert, its loss falls over the iterations, the model stays finite at grazing angles and is
zero below the horizon, and bad input raises a clear ValueError."""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest

from training.analytic import GGX, Lambert
from training.baselines.npf import NPFBRDF, fit_npf
from training.conventions import spherical_to_vector
from training.fit.dataset import build_training_set
from training.fit.sampling import sample_directions


def _median_rel(model, truth, seed: int = 4) -> float:
    wi, wo = sample_directions(3000, "hemisphere", seed=seed)
    return float(np.median(np.abs(model.fr(wi, wo) / truth.fr(wi, wo) - 1)))


def test_fit_recovers_ggx_plus_lambert():
    truth = GGX(alpha=0.15, kd=(0.3, 0.2, 0.1), ks=0.5)
    train = build_training_set(truth, 30_000, seed=1)
    model, rep = fit_npf(train, n=12_000, iterations=20)
    # stated tolerance: f_r within 1 % at the median pair, kd within 10 % (GGX's height-
    # correlated Smith term is close to, not exactly, a product G(theta_i) G(theta_o))
    assert _median_rel(model, truth) < 0.01
    np.testing.assert_allclose(model.kd, [0.3, 0.2, 0.1], rtol=0.1)
    losses = rep["loss_by_iteration"]
    assert len(losses) == 21 and losses[-1] < 0.1 * losses[0], losses
    assert all(b <= a for a, b in zip(losses, losses[1:]))  # damped steps never raise it
    assert rep["loss"] < 2e-3
    assert rep["memory_bytes"] == 4 * (3 * 3 * 90 + 3) == 3252


def test_fit_recovers_lambert():
    truth = Lambert(albedo=(0.6, 0.3, 0.2))
    train = build_training_set(truth, 8_000, seed=2)
    model, rep = fit_npf(train, n=8_000, iterations=4)
    assert _median_rel(model, truth) < 0.02
    assert rep["loss"] < 5e-3


def test_model_finite_at_grazing_and_zero_below():
    truth = GGX(alpha=0.3, kd=(0.2, 0.2, 0.2), ks=0.4)
    model, _ = fit_npf(build_training_set(truth, 6_000, seed=3), n=6_000, iterations=3)
    theta = np.array([0.0, 1.0, 1.5, 1.5707])
    for dphi in (0.0, np.pi):
        wi = spherical_to_vector(theta, np.zeros_like(theta))
        wo = spherical_to_vector(theta[::-1], np.full_like(theta, dphi))
        f = model.fr(wi, wo)
        assert f.shape == (4, 3) and np.isfinite(f).all() and (f >= 0).all()
    wi, wo = sample_directions(500, "hemisphere", seed=3)
    assert (model.fr(wi * np.array([1.0, 1.0, -1.0]), wo) == 0).all()


def test_bad_input_raises_value_error():
    ones = np.ones((90, 3))
    with pytest.raises(ValueError, match="d must be finite"):
        NPFBRDF(-ones, ones, ones, np.zeros(3))
    with pytest.raises(ValueError, match="shape"):
        NPFBRDF(np.ones(90), ones, ones, np.zeros(3))
    with pytest.raises(ValueError, match="equal lengths"):
        NPFBRDF(ones, np.ones((45, 3)), ones, np.zeros(3))
    with pytest.raises(ValueError, match="kd must be finite"):
        NPFBRDF(ones, ones, ones, np.array([np.nan, 0, 0]))
    train = build_training_set(GGX(), 200, seed=0)
    with pytest.raises(ValueError, match="n_nodes"):
        fit_npf(train, n_nodes=2)
    with pytest.raises(ValueError, match="iterations"):
        fit_npf(train, iterations=0)
    with pytest.raises(ValueError, match="need at least 16"):
        fit_npf(
            dataclasses.replace(
                train,
                x=train.x[:10],
                cos_i=train.cos_i[:10],
                target=train.target[:10],
                wi=train.wi[:10],
                wo=train.wo[:10],
            )
        )
    bad = dataclasses.replace(train, target=train.target.clone())
    bad.target[5, 1] = float("nan")
    with pytest.raises(ValueError, match="NaN"):
        fit_npf(bad)


def test_size_sweep_chart_places_the_tabulated_baselines(tmp_path):
    """bench-fit sizes puts Dupuy and NPF on its memory and cost axes from fit_accuracy.json,
    and times them with the networks in interleaved rounds."""
    from benchmarks.fitting.sizes import _analytic_points, chart, measure_costs

    npf = NPFBRDF(d=np.ones((90, 3)), f=np.full((90, 3), 0.1), g=np.ones((90, 3)), kd=[0.2] * 3)
    acc = {
        "materials": {"m": {"methods": {"npf": {"params": npf.params(), "summary": {"ssim": 0.9}}}}}
    }
    (tmp_path / "fit_accuracy.json").write_text(json.dumps(acc))
    doc = {
        "sizes": {"4": {"hidden": [4], "memory_bytes": 172, "ssim": 0.95}},
        "materials": ["m"],
    }
    _analytic_points(doc, tmp_path / "fit_accuracy.json", ["m"])
    row = doc["analytic"]["npf"]
    assert row["memory_bytes"] == 3252 and row["ssim"] == 0.9 and row["timed_with"] == "m"
    assert "dupuy" not in doc["analytic"]  # not in the file: no point
    measure_costs(doc, tmp_path / "fit_accuracy.json", rounds=3)
    for r in (row, doc["sizes"]["4"]):
        lo, hi = r["seconds_per_million_range"]
        assert 0 < lo <= r["seconds_per_million"] <= hi
    assert doc["costs"]["torch_threads"] >= 1 and "3 interleaved rounds" in doc["costs"]["how"]
    chart(doc, tmp_path / "sizes.png")
    assert (tmp_path / "sizes.png").stat().st_size > 1000


def test_size_sweep_costs_only_needs_a_stored_sweep(tmp_path, capsys):
    """bench-fit sizes --costs-only on a missing file: a clear error, nothing written."""
    from training.cli import main

    out = tmp_path / "none.json"
    assert main(["bench-fit", "sizes", "--costs-only", "--out", str(out)]) == 1
    assert "no size sweep to re-time" in capsys.readouterr().err and not out.exists()
