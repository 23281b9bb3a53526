"""Fitting: samplers, loss, small real fits recovering analytic BRDFs, determinism, reports."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import torch

from training.analytic import GGX, Lambert
from training.fit import FitConfig, fit_brdf, fit_to_file, report_path
from training.fit.dataset import build_training_set
from training.fit.sampling import sample_directions
from training.loss import eq1_error, eq1_residual, eq1_target

SMALL = dict(
    sampling="rusinkiewicz",
    samples=20_000,
    holdout=5_000,
    max_epochs=12,
    batch_size=1024,
    lr=5e-3,
    patience=None,
    init="torch",  # the small fits' recipe, fixed here (the defaults are for 8e5 pairs)
    adam_beta2=0.999,
    haze_eps=1e-3,
    revive_until=None,
    progress=False,
)


def test_samplers_valid_and_distributed():
    wi, wo = sample_directions(20_000, "rusinkiewicz", seed=3)
    assert wi.shape == wo.shape == (20_000, 3)
    assert (wi[:, 2] > 0).all() and (wo[:, 2] > 0).all()
    np.testing.assert_allclose(np.linalg.norm(wi, axis=1), 1, atol=1e-9)
    h = (wi + wo) / np.linalg.norm(wi + wo, axis=1, keepdims=True)
    theta_h = np.arccos(np.clip(h[:, 2], -1, 1))
    # Rusinkiewicz sampling crowds pairs near the specular direction, hemisphere does not
    hi, ho = sample_directions(20_000, "hemisphere", seed=3)
    hh = (hi + ho) / np.linalg.norm(hi + ho, axis=1, keepdims=True)
    assert (theta_h < 0.2).mean() > 3 * (np.arccos(hh[:, 2]) < 0.2).mean()
    # isotropic samples keep h in the x-z plane, anisotropic ones spread phi_h
    assert np.abs(h[:, 1]).max() < 1e-9
    ai, ao = sample_directions(5_000, "rusinkiewicz", seed=3, anisotropic=True)
    ah = ai + ao
    assert np.abs(ah[:, 1]).mean() > 0.1
    a2, _ = sample_directions(20_000, "rusinkiewicz", seed=3)
    np.testing.assert_array_equal(wi, a2)
    with pytest.raises(ValueError, match="unknown sampling"):
        sample_directions(10, "stratified")


def test_eq1_matches_formula_in_torch_and_numpy():
    f_true = torch.tensor([[[0.5, 2.0, 10.0]]])
    f_pred = torch.tensor([[[0.4, 2.0, 12.0]]])
    cos = torch.tensor([[[0.5]]])
    target = eq1_target(f_true, cos)
    got = eq1_residual(f_pred, cos, target)
    assert isinstance(got, torch.Tensor)
    want = np.log1p(np.array([0.5, 2, 10]) * 0.5) - np.log1p(np.array([0.4, 2, 12]) * 0.5)
    np.testing.assert_allclose(got.numpy().ravel(), np.abs(want), rtol=1e-6)
    torch.testing.assert_close(eq1_error(f_pred, f_true, cos), got, rtol=0, atol=0)
    a, b, c = (t.double().numpy() for t in (f_pred, f_true, cos))
    got_np = eq1_error(a, b, c)
    assert isinstance(got_np, np.ndarray)
    np.testing.assert_array_equal(got_np, np.abs(np.log1p(b * c) - np.log1p(a * c)))
    np.testing.assert_array_equal(eq1_residual(a, c, eq1_target(b, c)), got_np)


def test_fit_recovers_lambert_within_2_percent():
    brdf = Lambert(albedo=(0.7, 0.4, 0.2))
    result = fit_brdf(brdf, FitConfig(**SMALL))
    hist = [h["heldout"][0] for h in result.history]
    assert hist[-1] < 0.5 * hist[0], "loss must fall"
    wi, wo = sample_directions(5_000, "hemisphere", seed=99)
    model = result.model().to_weights()
    rel = np.abs(model.fr(wi, wo) / brdf.fr(wi, wo) - 1)
    # stated tolerance: median relative error < 2 %, 95th percentile < 6 %
    assert np.median(rel) < 0.02 and np.quantile(rel, 0.95) < 0.06, (np.median(rel), rel.max())


def test_fit_recovers_ggx_in_brdf_and_image_space():
    from training.evaluate import ProtocolConfig, evaluate

    brdf = GGX(alpha=0.3, kd=(0.3, 0.2, 0.1), ks=0.6)
    result = fit_brdf(brdf, FitConfig(**{**SMALL, "max_epochs": 15}))
    model = result.model().to_weights()
    scores = evaluate(model, brdf, ProtocolConfig(size=48, env_samples=32, brdf_samples=20_000))
    # stated tolerance for this small fit: log-L1 < 0.02 and mean SSIM > 0.98
    assert scores["summary"]["log_l1"] < 0.02, scores["summary"]
    assert scores["summary"]["ssim"] > 0.98, scores["summary"]


def test_fit_is_deterministic_and_reports(tmp_path):
    cfg = dict(SMALL, samples=4_000, holdout=1_000, max_epochs=2)
    a, b = tmp_path / "a.nbrdf.json", tmp_path / "b.nbrdf.json"
    rep = fit_to_file("lambert:albedo=0.5", a, FitConfig(**cfg))
    fit_to_file("lambert:albedo=0.5", b, FitConfig(**cfg))
    assert a.read_bytes() == b.read_bytes()
    c = tmp_path / "c.nbrdf.json"
    fit_to_file("lambert:albedo=0.5", c, FitConfig(**{**cfg, "seed": 1}))
    assert c.read_bytes() != a.read_bytes()
    saved = json.loads(report_path(a).read_text())
    assert report_path(a).name == "a.fit.json"
    for key in ("epochs", "seconds", "train_loss", "heldout_loss", "options", "source_sha256"):
        assert key in saved
    assert saved["epochs"] == 2 and len(saved["history"]) == 2
    assert saved["options"]["samples"] == 4_000
    assert rep["heldout_loss"] == saved["heldout_loss"]
    assert math.isfinite(saved["train_loss"])


def test_training_set_rejects_bad_sources():
    class NaNBRDF:
        name, anisotropic = "nan", False

        def fr(self, wi, wo):
            out = np.full((len(wi), 3), 0.2)
            out[::7] = np.nan
            return out

    class Zero:
        name, anisotropic = "zero", False

        def fr(self, wi, wo):
            return np.zeros((len(wi), 3))

    with pytest.raises(ValueError, match="NaN"):
        build_training_set(NaNBRDF(), 1_000)
    with pytest.raises(ValueError, match="zero at every"):
        build_training_set(Zero(), 1_000)


def test_config_validation():
    with pytest.raises(ValueError, match="sampling"):
        FitConfig(sampling="grid").validate()
    with pytest.raises(ValueError, match="lr"):
        FitConfig(lr=-1).validate()


def test_anisotropic_fit_recovers_aniso_ggx_where_isotropic_cannot():
    from training.analytic import AnisoGGX
    from training.evaluate import ProtocolConfig, evaluate

    brdf = AnisoGGX(alpha_x=0.08, alpha_y=0.35, kd=(0.2, 0.15, 0.1), ks=0.6)
    proto = ProtocolConfig(size=48, env_samples=32, brdf_samples=20_000)
    cfg = dict(SMALL, samples=40_000, holdout=5_000, max_epochs=10)
    aniso = fit_brdf(brdf, FitConfig(**cfg, anisotropic=True)).model().to_weights()
    assert aniso.anisotropic
    got = evaluate(aniso, brdf, proto)["summary"]
    # stated tolerance: SSIM > 0.98, log-L1 (all four angles sampled) < 0.03
    assert got["ssim"] > 0.98 and got["log_l1"] < 0.03, got
    with pytest.warns(UserWarning, match="anisotropic source"):
        iso = fit_brdf(brdf, FitConfig(**cfg)).model().to_weights()
    base = evaluate(iso, brdf, proto)["summary"]
    assert base["ssim"] < got["ssim"] - 0.05 and base["log_l1"] > 2 * got["log_l1"], base


@pytest.mark.parametrize("revive_until", [None, 1.0])
def test_fit_batch_equals_separate_fits(revive_until):
    """A stacked fit equals separate fits, with dead-unit revival too (each material draws its
    revived units from its own generator)."""
    from training.fit.run import sets_for
    from training.fit.train import fit_sets

    small = {**SMALL, "samples": 6_000, "holdout": 1_000, "max_epochs": 3}
    cfg = FitConfig(**{**small, "revive_until": revive_until})
    brdfs = [GGX(alpha=0.1, kd=0.2, ks=0.5), Lambert(albedo=0.4)]
    sets = [sets_for(b, cfg) for b in brdfs]
    one = [fit_sets([t], [h], cfg) for t, h in sets]
    batch = fit_sets([t for t, _ in sets], [h for _, h in sets], cfg)
    assert batch.revived == [r.revived[0] for r in one]
    if revive_until is not None:
        assert all(batch.revived), batch.revived  # the case tests revival only if it happens
    for j, r in enumerate(one):
        torch.testing.assert_close(batch.flat[j], r.flat[0], rtol=1e-4, atol=1e-5)
        assert abs(batch.heldout_eq1[j] - r.heldout_eq1[0]) < 1e-5


def test_straight_through_keeps_values_and_passes_gradients():
    from training.fit.train import train_activation
    from training.model import expm1_relu

    raw = torch.tensor([-2.0, -0.1, 0.0, 0.5], requires_grad=True)
    f = train_activation(raw, straight_through=True)
    torch.testing.assert_close(f, expm1_relu(raw.detach()))
    f.sum().backward()
    torch.testing.assert_close(raw.grad, torch.exp(raw.detach()))
    raw.grad = None
    train_activation(raw, straight_through=False).sum().backward()
    assert raw.grad[:2].abs().max() == 0  # the clamp stops gradients below zero


def test_straight_through_revives_a_dead_output_channel():
    """Output channels negative on every training pair never learn with the plain clamp and do
    with ``straight_through`` (here channel 2 is pushed below zero; the seed-0 init of an 8x8
    network also starts with channel 0 dead)."""
    from training.fit.run import sets_for
    from training.fit.train import fit_sets, init_flat
    from training.model import batched_raw, flatten, unflatten

    hidden = (8, 8)
    brdf = Lambert(albedo=(0.7, 0.4, 0.2))
    cfg = FitConfig(**{**SMALL, "hidden": hidden, "max_epochs": 6})
    train, held = sets_for(brdf, cfg)
    layers = [
        (w.clone(), b.clone()) for w, b in unflatten(init_flat(1, hidden, "torch", 0), hidden)
    ]
    layers[-1][1][0, 2] -= batched_raw(layers, train.x[None])[0, :, 2].max() + 0.2
    init = flatten(layers)
    dead = (batched_raw(unflatten(init, hidden), train.x[None])[0] <= 0).all(0)
    assert dead[2] and dead.sum() >= 1
    wi, wo = sample_directions(2_000, "hemisphere", seed=3)
    out = {}
    for st in (False, True):
        c = FitConfig(**{**cfg.to_dict(), "straight_through": st})
        f = fit_sets([train], [held], c, init=init.clone()).model().to_weights().fr(wi, wo)
        out[st] = np.median(f / brdf.fr(wi, wo), axis=0)
    assert np.all(out[False][dead.numpy()] == 0), out
    assert np.all(np.abs(out[True] - 1) < 0.05), out
