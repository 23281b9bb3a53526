"""Autoencoder: flattening order, RGB permutations, renderer properties, loss, training."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
import torch

from training.analytic import ggx_fr, lambert_fr
from training.autoencoder.config import AEConfig
from training.autoencoder.data import PERMUTATIONS, AEData, load_split, permute_flat
from training.autoencoder.metrics import (
    LitPixelLoss,
    SphereRenderer,
    image_metrics,
    shared_input_forward,
)
from training.autoencoder.train import Trainer, load_model
from training.model import batched_forward, flatten, unflatten
from training.render import light_direction, render_directional, sphere_geometry, tonemap_gamma
from training.weights import NetworkWeights

TINY = ["blue-acrylic", "gold-metallic-paint", "white-fabric", "chrome", "red-fabric"]


def random_weights(seed: int = 0) -> NetworkWeights:
    rng = np.random.default_rng(seed)
    shapes = [(21, 6), (21, 21), (3, 21)]
    return NetworkWeights([(rng.normal(0, 0.3, s), rng.normal(0, 0.1, s[0])) for s in shapes])


def test_flat_order_and_round_trip():
    w = random_weights()
    flat = w.flat()
    assert flat.shape == (675,)
    (w1, b1), (w2, b2), (w3, b3) = w.layers
    assert np.array_equal(flat[:126], w1.ravel())  # W1 row-major (out x in)
    assert flat[1] == w1[0, 1] and flat[6] == w1[1, 0]
    assert np.array_equal(flat[126:147], b1)
    assert np.array_equal(flat[147:588], w2.ravel())
    assert np.array_equal(flat[-3:], b3)
    back = NetworkWeights.from_flat(flat)
    pairs = [(a, b) for la, lb in zip(back.layers, w.layers) for a, b in zip(la, lb)]
    assert all(np.array_equal(a, b) for a, b in pairs)
    t = torch.from_numpy(np.stack([flat, flat * 2]))
    assert torch.equal(flatten(unflatten(t)), t)


def test_permute_flat_matches_permute_channels():
    w = random_weights(1)
    x = np.random.default_rng(2).uniform(-1, 1, (50, 6)).astype(np.float32)
    for perm in PERMUTATIONS:
        got = permute_flat(w.flat()[None], perm)[0]
        assert np.array_equal(got, w.permute_channels(perm).flat())
        out = NetworkWeights.from_flat(got).evaluate(x)
        np.testing.assert_allclose(out, w.evaluate(x)[:, list(perm)], rtol=1e-6)
    assert len(set(PERMUTATIONS)) == 6 and PERMUTATIONS[0] == (0, 1, 2)


def test_committed_split_is_80_20():
    split = load_split()
    assert len(split["train"]) == 80 and len(split["test"]) == 20
    assert not set(split["train"]) & set(split["test"])


def test_renderer_black_outside_disc_and_lambert_cosine():
    geom = sphere_geometry(32, torch.float64)
    albedo = torch.tensor([0.2, 0.5, 0.8], dtype=torch.float64)
    img = render_directional(lambda wi, wo: lambert_fr(wi, wo, albedo), geom, 45.0, 30.0)
    assert torch.all(img[~geom.mask] == 0)
    l = light_direction(45.0, 30.0).double()
    cos = (geom.normal @ l).clamp(min=0)
    expected = albedo / math.pi * cos[:, None]
    torch.testing.assert_close(img[geom.mask], expected, rtol=1e-9, atol=1e-12)


def test_renderer_mirror_symmetry():
    """An isotropic BRDF under a light mirrored about the x-z plane gives the image flipped
    top to bottom (row i <-> size - 1 - i)."""
    geom = sphere_geometry(32, torch.float64)

    def fr(wi, wo):
        return ggx_fr(wi, wo, 0.2, torch.tensor([0.1, 0.2, 0.3]), torch.tensor([0.9, 0.8, 0.7]))

    a = render_directional(fr, geom, 45.0, 30.0)
    b = render_directional(fr, geom, 45.0, -30.0)
    torch.testing.assert_close(a, torch.flip(b, [0]), rtol=1e-7, atol=1e-10)
    c = render_directional(fr, geom, 45.0, 0.0)
    torch.testing.assert_close(c, torch.flip(c, [0]), rtol=1e-7, atol=1e-10)


def test_fast_loss_equals_whole_image_mse():
    flat = torch.from_numpy(np.stack([random_weights(s).flat() for s in range(3)]))
    other = flat * 0.9
    renderer, fast = SphereRenderer(24), LitPixelLoss(24)
    slow = ((renderer.loss_images(other) - renderer.loss_images(flat)) ** 2).mean()
    got = fast.loss(fast.images(other), fast.images(flat))
    torch.testing.assert_close(got, slow, rtol=1e-5, atol=1e-9)
    x = torch.rand(100, 6)
    torch.testing.assert_close(shared_input_forward(flat, x), batched_forward(flat, x))


def test_image_metrics_identity_and_difference():
    a = np.random.default_rng(0).uniform(0, 1, (2, 16, 16, 3)).astype(np.float32)
    m = image_metrics(a, a)
    assert np.allclose(m["mae"], 0) and np.allclose(m["ssim"], 1)
    m2 = image_metrics(a * 0.5, a)
    assert np.all(m2["mae"] > 0.05) and np.all(m2["ssim"] < 0.99)


@pytest.fixture(scope="module")
def tiny_data(released_dir) -> AEData:
    from training.formats import keras_h5

    flats = {n: keras_h5.read(released_dir / f"{n}.h5").flat() for n in TINY}
    split = {"train": TINY[:4], "test": TINY[4:]}
    return AEData(flats, {n: "merl" for n in TINY}, split)


def tiny_config(**kw) -> AEConfig:
    base = dict(
        encoder_hidden=(32,),
        decoder_hidden=(32,),
        render_size=16,
        highlight_patch=8,  # the default's path, small: a window of a 64 px render
        highlight_patch_render_size=64,
        epochs=20,
        batch_size=12,
        lr=3e-3,
        checkpoint_every=10,
        eval_every=10,
        input_noise=0.0,
    )
    base.update(kw)
    return AEConfig(**base)


def test_tiny_training_lowers_loss(tiny_data, tmp_path):
    cfg = tiny_config()
    report = Trainer(cfg, tiny_data, tmp_path, progress=False).run()
    hist = report["history"]
    assert len(hist) == 20 and report["n_train_samples"] == 24
    assert hist[-1]["train_loss"] < 0.5 * hist[0]["train_loss"]
    saved = json.loads((tmp_path / "report.json").read_text())
    assert saved["parameters"]["decoder"] == report["parameters"]["decoder"]
    model, cfg2 = load_model(tmp_path / "autoencoder.pt")
    assert cfg2 == cfg and model.latent_dim == 32
    with pytest.raises(ValueError, match="different config"):
        Trainer(tiny_config(epochs=40), tiny_data, tmp_path, progress=False).run()


class Interrupted(Exception):
    pass


class InterruptingTrainer(Trainer):
    """Stops in the middle of epoch 5, as a killed run would (checkpoint at epoch 3)."""

    def batch_loss(self, idx, noise):
        if self.epoch == 4:
            raise Interrupted
        return super().batch_loss(idx, noise)


def test_training_resumes_from_checkpoint(tiny_data, tmp_path):
    cfg = tiny_config(epochs=6, checkpoint_every=3)
    with pytest.raises(Interrupted):
        InterruptingTrainer(cfg, tiny_data, tmp_path, progress=False).run()
    assert torch.load(tmp_path / "checkpoint.pt", weights_only=False)["epoch"] == 3
    assert not (tmp_path / "autoencoder.pt").exists()
    rep = Trainer(cfg, tiny_data, tmp_path, progress=False).run()
    assert rep["resumed"] and [h["epoch"] for h in rep["history"]] == list(range(1, 7))
    fresh = Trainer(cfg, tiny_data, tmp_path / "fresh", progress=False).run()
    # same seed, same data: the resumed run ends where an uninterrupted one does
    assert rep["history"][-1]["train_loss"] == pytest.approx(
        fresh["history"][-1]["train_loss"], rel=1e-4
    )


def test_weight_loss_mode_trains(tiny_data, tmp_path):
    rep = Trainer(tiny_config(loss="weights", epochs=10), tiny_data, tmp_path, False).run()
    assert rep["history"][-1]["train_loss"] < rep["history"][0]["train_loss"]
    assert np.isfinite(rep["final"]["test_image_loss"])


def test_config_validation():
    with pytest.raises(ValueError, match="loss"):
        AEConfig(loss="bogus").validate()
    with pytest.raises(ValueError, match="epochs"):
        AEConfig(epochs=0).validate()
    cfg = AEConfig(decoder_hidden=(8, 8))
    assert AEConfig.from_dict(json.loads(json.dumps(cfg.to_dict()))) == cfg


def test_default_decoder_size_is_about_105_nbrdfs():
    from training.autoencoder.train import build_model

    counts = build_model(AEConfig()).parameter_counts()
    assert 60_000 <= counts["decoder"] <= 80_000
    assert 90 <= counts["decoder_in_nbrdfs"] <= 120


def test_tonemap_clamps_low_values():
    t = tonemap_gamma(torch.tensor([0.0, -1.0, 1.0]))
    assert torch.allclose(t[:2], torch.tensor(1e-12) ** (1 / 2.2)) and t[2] == 1


def test_canonical_form_preserves_function_and_removes_permutations():
    from training.autoencoder.canonical import canonicalise, fit_reference

    nets = [random_weights(s) for s in range(4)]
    flats = np.stack([w.flat() for w in nets])
    ref = fit_reference(flats)
    canon = canonicalise(flats, ref)
    x = np.random.default_rng(3).uniform(-0.5, 0.5, (200, 6)).astype(np.float32)
    for w, c in zip(nets, canon):
        np.testing.assert_allclose(
            NetworkWeights.from_flat(c).raw(x), w.raw(x), rtol=1e-4, atol=1e-5
        )
    # a hidden-unit permutation and positive rescaling of a network: same canonical form
    (w1, b1), (w2, b2), (w3, b3) = nets[0].layers
    p, q = np.random.default_rng(4).permutation(21), np.random.default_rng(5).permutation(21)
    s = np.random.default_rng(6).uniform(0.5, 2.0, 21).astype(np.float32)
    shuffled = NetworkWeights(
        [(w1[p] * s[:, None], b1[p] * s), (w2[q][:, p] / s[None, :], b2[q]), (w3[:, q], b3)]
    )
    np.testing.assert_allclose(canonicalise(shuffled.flat(), ref), canon[0], rtol=1e-4, atol=1e-5)


def test_loss_renderer_matches_the_evaluation_protocol_renderer():
    """The AE's float32 sphere render equals the fitting issue's evaluation render (float64,
    ``training.evaluate.protocol``) of the same NBRDF under the same 45 degree light."""
    from training.evaluate.protocol import ProtocolConfig, render_views

    w = random_weights(7)
    cfg = ProtocolConfig(size=24, light_thetas_deg=(45.0,), environment=False)
    ref = render_views(w, cfg)["dir_45"]
    got = SphereRenderer(24).render_numpy(w.flat()[None])[0]
    np.testing.assert_allclose(got, ref, rtol=2e-4, atol=1e-6 * ref.max())


def test_probe_encoder_sees_the_function_not_the_unit_order():
    """With encoder_input='probes' the encoder's input is the same for a network and a
    function-preserving shuffle/rescale of its hidden units (the weights differ), and it
    is log(PROBE_EPS + f_r) at the stored probes."""
    from training.autoencoder.model import PROBE_EPS
    from training.autoencoder.train import build_model

    model = build_model(AEConfig(encoder_input="probes", n_probes=64))
    w = random_weights(7)
    (w1, b1), (w2, b2), (w3, b3) = w.layers
    p, q = np.random.default_rng(8).permutation(21), np.random.default_rng(9).permutation(21)
    s = np.random.default_rng(10).uniform(0.5, 2.0, 21).astype(np.float32)
    shuffled = NetworkWeights(
        [(w1[p] * s[:, None], b1[p] * s), (w2[q][:, p] / s[None, :], b2[q]), (w3[:, q], b3)]
    )
    flats = torch.from_numpy(np.stack([w.flat(), shuffled.flat()]).astype(np.float32))
    assert not torch.allclose(flats[0], flats[1])
    feats = model.probe_features(flats)
    assert feats.shape == (2, 3 * 64)
    torch.testing.assert_close(feats[0], feats[1], rtol=1e-4, atol=1e-5)
    direct = np.log(PROBE_EPS + w.evaluate(model.probe_x.numpy()))
    np.testing.assert_allclose(feats[0].numpy(), direct.reshape(-1), rtol=1e-4, atol=1e-5)
    z = model.encode(flats)
    torch.testing.assert_close(z[0], z[1], rtol=1e-4, atol=1e-5)


def test_probe_encoder_trains_and_round_trips(tiny_data, tmp_path):
    cfg = tiny_config(encoder_input="probes", n_probes=32, epochs=10)
    rep = Trainer(cfg, tiny_data, tmp_path, progress=False).run()
    assert rep["history"][-1]["train_loss"] < rep["history"][0]["train_loss"]
    model, cfg2 = load_model(tmp_path / "autoencoder.pt")
    assert cfg2.encoder_input == "probes" and model.probe_x.shape == (32, 6)
    flat = torch.from_numpy(tiny_data.stack(["blue-acrylic"]))
    assert torch.isfinite(model(flat)).all()
    with pytest.raises(ValueError, match="encoder_input"):
        AEConfig(encoder_input="pixels").validate()


def test_relative_image_loss_weighs_dark_and_bright_materials_alike():
    from training.autoencoder.metrics import RELATIVE_FLOOR

    loss = LitPixelLoss(size=16)
    target = torch.full((2, 16 * 16, 3), 0.5)  # every pixel lit
    target[1] = 0.05  # a dark material
    pred = target * 1.1  # the same 10 % error on both
    plain = loss.loss(pred, target)
    rel = loss.loss(pred, target, relative=True)
    per = ((pred - target) ** 2).flatten(1).sum(1) / loss.norm
    energy = (target**2).flatten(1).sum(1) / loss.norm
    assert plain == pytest.approx(per.mean().item())
    assert rel == pytest.approx((per / (energy + RELATIVE_FLOOR)).mean().item())
    # plain MSE: the bright material's error dominates; relative: much closer to even
    assert per[0] / per[1] == pytest.approx(100.0, rel=1e-4)
    rel_per = per / (energy + RELATIVE_FLOOR)
    assert rel_per[0] / rel_per[1] < 6.0
