"""Label fit: the fast pdfs equal the samplers', the objective is the real variance, the fit
finds lower variance than other parameters, and the predictor/schema round trips."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from training.importance.labels import (
    FastPdf,
    LabelConfig,
    build_viewset,
    fit_labels,
    model_pdf,
    objective,
)
from training.importance.samplers import PhongMix

SMALL = LabelConfig(views_deg=(0.0, 45.0, 75.0), n_dirs=1024, grid=(12, 8), starts=2)


@pytest.fixture(scope="module")
def flats(released_dir):
    from training.formats import keras_h5

    names = ["chrome", "white-fabric"]
    return names, np.stack([keras_h5.read(released_dir / f"{n}.h5").flat() for n in names])


def test_fast_pdf_equals_sampler_pdf(flats):
    names, flat = flats
    vs = build_viewset(flat, SMALL)
    fast = FastPdf(vs)
    for model, shape in (("phong", 150.0), ("ggx", 0.12)):
        s, w = torch.tensor([shape]).double(), torch.tensor([0.6]).double()
        a = fast.mixture(model, s, w)[0, 0]
        b = model_pdf(model, s[0], w[0], vs)
        assert torch.allclose(a, b, rtol=1e-9, atol=1e-12)


def test_objective_is_the_estimator_variance(flats):
    """J from the fixed proposal set equals the relative variance measured by sampling."""
    names, flat = flats
    vs = build_viewset(flat[:1], SMALL)
    g_fn_flat = torch.from_numpy(flat[:1])
    from training.render import nbrdf_fr

    fr = nbrdf_fr(g_fn_flat)
    sampler = PhongMix(300.0, 0.7)
    wo = vs.wo[1].expand(200_000, 3)  # the 45 degree view
    u = torch.rand(200_000, 3, generator=torch.Generator().manual_seed(0), dtype=torch.float64)
    wi, pdf = sampler.sample(wo, u)
    f = fr(wi.float(), wo.float())[0].double()
    g = (f * torch.tensor([0.2126, 0.7152, 0.0722]).double()).sum(-1) * wi[:, 2].clamp(min=0)
    est = g / pdf
    measured = float(est.var() / est.mean() ** 2)
    one_view = LabelConfig(views_deg=(45.0,), n_dirs=20_000)
    vs1 = build_viewset(flat[:1], one_view)
    j = float(
        objective("phong", torch.tensor(300.0).double(), torch.tensor(0.7).double(), vs1.g[0], vs1)
    )
    assert j == pytest.approx(measured, rel=0.25)


def test_fit_beats_other_parameters_and_orders_materials(flats):
    names, flat = flats
    labels = fit_labels(flat, names, SMALL)
    vs = build_viewset(flat, SMALL)
    for k, n in enumerate(names):
        lab = labels[n]["phong"]
        best = lab["objective"]
        assert best <= lab["grid_best"] + 1e-9
        for s, w in ((10.0, 0.5), (1000.0, 0.5), (lab["exponent"] * 3, lab["weight"])):
            other = float(
                objective("phong", torch.tensor(s).double(), torch.tensor(w).double(), vs.g[k], vs)
            )
            assert best <= other * (1 + 1e-6)
        assert labels[n]["ggx"]["objective"] <= labels[n]["ggx"]["grid_best"] + 1e-9
    chrome, fabric = labels["chrome"], labels["white-fabric"]
    assert chrome["phong"]["exponent"] > 10 * fabric["phong"]["exponent"]
    assert chrome["ggx"]["alpha"] < fabric["ggx"]["alpha"]
    assert chrome["phong"]["weight"] > fabric["phong"]["weight"]
    # model-based sampling beats cosine by far on chrome
    assert chrome["phong"]["objective"] < 0.1 * chrome["cosine_objective"]


def test_fit_rejects_mismatched_input(flats):
    names, flat = flats
    with pytest.raises(ValueError, match="names"):
        fit_labels(flat, names[:1], SMALL)
    bad = flat.copy()
    bad[0, -3:] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        fit_labels(bad, names, SMALL)


def test_predictor_learns_and_round_trips(tmp_path):
    from training.importance.predictor import Predictor, PredictorConfig, load_predictor, train

    rng = np.random.default_rng(0)
    z = rng.normal(size=(80, 32)).astype(np.float32)
    t = np.stack(
        [1 + z[:, 0], 0.5 + 0.1 * np.tanh(z[:, 1]), -1 + 0.3 * z[:, 2], 0.5 + 0.1 * z[:, 3]], 1
    )
    state = train(z, t, PredictorConfig(epochs=300, latent_noise=0.0, weight_decay=0.0))
    pred = Predictor(state)
    err = np.abs(pred.predict_targets(z) - t).mean(0)
    assert (err < 0.5 * np.abs(t - t.mean(0)).mean(0)).all(), err
    torch.save(state, tmp_path / "is.pt")
    again = load_predictor(tmp_path / "is.pt")
    assert np.allclose(again.predict_targets(z), pred.predict_targets(z))
    p = again.predict(z[:3])[0]
    assert 1.0 <= p["phong"]["exponent"] <= 20000 and 0 <= p["phong"]["weight"] <= 0.99
    with pytest.raises(ValueError, match="shape"):
        again.predict(np.zeros((2, 31)))
    with pytest.raises(ValueError, match="NaN"):
        again.predict(np.full((1, 32), np.nan))
    # far out-of-distribution latents still give parameters inside the valid ranges
    far = again.predict(np.full((1, 32), 1e4, dtype=np.float32))[0]
    assert math.isfinite(far["ggx"]["alpha"]) and 1e-3 <= far["ggx"]["alpha"] <= 1.0
    (tmp_path / "bad.pt").write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="cannot load"):
        load_predictor(tmp_path / "bad.pt")
