"""The highlight patch of the autoencoder's image loss (``LitPixelLoss(patch=...)``)."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from training.autoencoder.config import AEConfig
from training.autoencoder.metrics import (
    LitPixelLoss,
    highlight_patch_inputs,
    shared_input_forward,
)
from training.autoencoder.refine import RefineConfig, refine_config_for
from training.render import nbrdf_fr, render_directional, sphere_geometry, tonemap_gamma
from training.weights import NetworkWeights


def random_flat(k: int = 3) -> torch.Tensor:
    rows = []
    for seed in range(k):
        rng = np.random.default_rng(seed)
        shapes = [(21, 6), (21, 21), (3, 21)]
        w = NetworkWeights([(rng.normal(0, 0.3, s), rng.normal(0, 0.1, s[0])) for s in shapes])
        rows.append(w.flat())
    return torch.tensor(np.stack(rows), dtype=torch.float64)


@pytest.mark.parametrize("theta", [30.0, 45.0])
def test_patch_is_the_crop_of_a_full_render_around_the_highlight(theta):
    size, patch = 128, 16
    flat = random_flat()
    full = render_directional(nbrdf_fr(flat), sphere_geometry(size, torch.float64), theta, 0.0)
    x, cos = highlight_patch_inputs(patch, size, theta)
    got = (shared_input_forward(flat, x.double()) * cos.double()[:, None]).reshape(
        -1, patch, patch, 3
    )
    h = np.array([math.sin(math.radians(theta)), 0.0, 1 + math.cos(math.radians(theta))])
    h /= np.linalg.norm(h)
    cj, ci = int((h[0] + 1) / 2 * size), int((1 - h[1]) / 2 * size)
    crop = full[:, ci - patch // 2 : ci + patch // 2, cj - patch // 2 : cj + patch // 2]
    # the patch inputs are float32: agreement to float32 precision of the directions
    torch.testing.assert_close(got, crop, rtol=2e-3, atol=2e-4)
    # the window's centre normal is the half vector (within one pixel)
    geom = sphere_geometry(size, torch.float64)
    rows, cols = torch.nonzero(geom.mask, as_tuple=True)
    centre = geom.normal[(rows == ci) & (cols == cj)][0].numpy()
    assert math.degrees(math.acos(min(1.0, float(centre @ h)))) < 2 * 180 / size


def test_no_patch_is_the_previous_loss_and_the_patch_adds_a_weighted_term():
    flat = random_flat().float()
    plain, with_patch = LitPixelLoss(24), LitPixelLoss(24, patch=8, patch_render_size=96)
    assert plain.x.shape[0] == with_patch.n_main
    a, b = plain.images(flat * 0.9), plain.images(flat)
    pa, pb = with_patch.images(flat * 0.9), with_patch.images(flat)
    assert pa.shape[1] == with_patch.n_main + 64
    torch.testing.assert_close(pa[:, : with_patch.n_main], a)
    for relative in (False, True):
        main = plain.per_material(a, b, relative)
        tail_pred, tail_target = pa[:, with_patch.n_main :], pb[:, with_patch.n_main :]
        patch = ((tail_pred - tail_target) ** 2).flatten(1).sum(1) / (64 * 3)
        if relative:
            patch = patch / ((tail_target**2).flatten(1).sum(1) / (64 * 3) + 1e-2)
        torch.testing.assert_close(with_patch.per_material(pa, pb, relative), main + patch)
    half = LitPixelLoss(24, patch=8, patch_render_size=96, patch_weight=0.5)
    tail = ((pa - pb)[:, with_patch.n_main :] ** 2).flatten(1).sum(1) / (64 * 3)
    torch.testing.assert_close(half.per_material(pa, pb), plain.per_material(a, b) + 0.5 * tail)


def test_patch_tells_sharp_lobes_apart_where_the_64px_view_barely_does():
    """Two Blinn-Phong lobes, exponents 500 and 4000: their 64 px renders differ little, the
    48 px window of their 512 px renders around the highlight a lot."""
    from training.analytic import BlinnPhong

    bp_sharp, bp_broad = BlinnPhong(kd=0.02, ks=1.0, n=4000.0), BlinnPhong(kd=0.02, ks=1.0, n=500.0)
    main = sphere_geometry(64, torch.float64)

    def views(brdf):
        img = tonemap_gamma(render_directional(brdf.fr, main, 45.0, 0.0))
        geom = sphere_geometry(512, torch.float64)
        big = tonemap_gamma(render_directional(brdf.fr, geom, 45.0, 0.0))
        h = np.array([math.sin(math.radians(45)), 0.0, 1 + math.cos(math.radians(45))])
        h /= np.linalg.norm(h)
        cj, ci = int((h[0] + 1) / 2 * 512), int((1 - h[1]) / 2 * 512)
        return img, big[ci - 24 : ci + 24, cj - 24 : cj + 24]

    (m1, p1), (m2, p2) = views(bp_sharp), views(bp_broad)
    main_mse = float(((m1 - m2) ** 2).mean())
    patch_mse = float(((p1 - p2) ** 2).mean())
    assert patch_mse > 20 * main_mse


def test_models_saved_before_the_patch_load_without_it(tmp_path):
    from training.autoencoder.train import build_model, load_model, save_model

    cfg = AEConfig(latent_dim=4, encoder_hidden=(8,), decoder_hidden=(8,), n_probes=16)
    save_model(build_model(cfg), cfg, tmp_path / "new.pt")
    assert load_model(tmp_path / "new.pt")[1].highlight_patch == 48
    blob = torch.load(tmp_path / "new.pt", weights_only=True)
    blob["config"] = {k: v for k, v in blob["config"].items() if not k.startswith("highlight")}
    torch.save(blob, tmp_path / "old.pt")
    assert load_model(tmp_path / "old.pt")[1].highlight_patch == 0


def test_config_carries_the_patch_to_the_refinement_and_validates():
    cfg = AEConfig(highlight_patch=48, highlight_patch_weight=0.1)
    cfg.validate()
    assert AEConfig.from_dict(cfg.to_dict()) == cfg
    assert AEConfig().highlight_patch == 48  # the shipped model's loss is the default

    class Prior:
        train_max_distance = 6.0

    rc = refine_config_for(cfg, Prior())
    assert (rc.highlight_patch, rc.highlight_patch_weight) == (48, 0.1)
    assert RefineConfig.from_dict({"steps": 5}).highlight_patch == 0
    for bad in (
        dict(highlight_patch=-1),
        dict(highlight_patch=600),
        dict(highlight_patch_weight=-1),
    ):
        with pytest.raises(ValueError, match="highlight_patch"):
            AEConfig(**bad).validate()
    with pytest.raises(ValueError, match="patch must be"):
        highlight_patch_inputs(0, 64, 45.0)
