"""The Mitsuba 3 ``nbrdf`` plugin against this project's torch NBRDF, samplers and renderer."""

from __future__ import annotations

import numpy as np
import pytest
import torch

from training.importance.convergence import render_progressive
from training.importance.samplers import GGXMix, PhongMix
from training.importance.scenes import Scene
from training.render import nbrdf_fr, sphere_geometry

mitsuba = pytest.importorskip("mitsuba")


@pytest.fixture(scope="module")
def mi():
    from training.importance.mitsuba_plugin import _mitsuba, register

    _mitsuba().set_variant("llvm_ad_rgb")  # register() keeps the variant a test left set
    return register()


@pytest.fixture(scope="module")
def gold(tmp_path_factory, released_dir):
    from training.formats import keras_h5, save_weights

    w = keras_h5.read(released_dir / "gold-metallic-paint.h5")
    path = tmp_path_factory.mktemp("mi") / "gold.nbrdf.json"
    save_weights(w, path)
    return w, path


def _dirs(rng, n):
    v = rng.normal(size=(n, 3))
    v[:, 2] = np.abs(v[:, 2]) + 1e-3
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _vec(mi, a):
    return mi.Vector3f(*(a[:, c].astype(np.float32) for c in range(3)))


@pytest.mark.parametrize("model", ["phong", "ggx"])
def test_eval_and_pdf_match_torch(mi, gold, model):
    import drjit as dr

    w, path = gold
    params = {"exponent": 27.0} if model == "phong" else {"alpha": 0.25}
    bsdf = mi.load_dict(
        {"type": "nbrdf", "filename": str(path), "model": model, "weight": 0.7, **params}
    )
    rng = np.random.default_rng(0)
    wi, wo = _dirs(rng, 2000), _dirs(rng, 2000)
    si = dr.zeros(mi.SurfaceInteraction3f, len(wo))
    si.wi = _vec(mi, wo)  # Mitsuba's wi is our wo (towards the viewer)
    ctx = mi.BSDFContext()
    value = np.array(bsdf.eval(ctx, si, _vec(mi, wi))).T
    ref = (
        nbrdf_fr(torch.from_numpy(w.flat()[None]))(
            torch.from_numpy(wi).float(), torch.from_numpy(wo).float()
        )[0]
        .double()
        .numpy()
    )
    ref = ref * wi[:, 2:3]
    assert np.abs(value - ref).max() <= 1e-4 * max(1.0, np.abs(ref).max())
    pdf = np.array(bsdf.pdf(ctx, si, _vec(mi, wi)))
    sampler = PhongMix(27.0, 0.7) if model == "phong" else GGXMix(0.25, 0.7)
    ref_pdf = sampler.pdf(torch.from_numpy(wi), torch.from_numpy(wo)).numpy()
    np.testing.assert_allclose(pdf, ref_pdf, rtol=2e-3, atol=1e-6)


@pytest.mark.parametrize("model", ["phong", "ggx"])
def test_sphere_render_matches_our_renderer(mi, gold, model):
    """A sphere under a constant white sky, BSDF sampling only (``direct`` integrator with no
    emitter samples), 32 x 32, orthographic camera on +z, as ``training.render``'s frame.
    Tolerance: disc-mean radiance within 1 %, mean absolute per-pixel difference within 6 % of
    the mean (Monte Carlo noise of 512 + 1024 spp), pixels with r < 0.85 (edge pixels are
    partially covered in Mitsuba)."""
    w, path = gold
    size = 32
    params = {"exponent": 27.0} if model == "phong" else {"alpha": 0.25}
    scene = mi.load_dict(
        {
            "type": "scene",
            "integrator": {"type": "direct", "emitter_samples": 0, "bsdf_samples": 1},
            "sensor": {
                "type": "orthographic",
                "to_world": mi.ScalarTransform4f().look_at(
                    origin=[0, 0, 3], target=[0, 0, 0], up=[0, 1, 0]
                ),
                "film": {
                    "type": "hdrfilm",
                    "width": size,
                    "height": size,
                    "rfilter": {"type": "box"},
                    "pixel_format": "rgb",
                },
                "sampler": {"type": "independent", "sample_count": 512},
            },
            "emitter": {"type": "constant", "radiance": {"type": "rgb", "value": [1.0, 1.0, 1.0]}},
            "shape": {
                "type": "sphere",
                "bsdf": {
                    "type": "nbrdf",
                    "filename": str(path),
                    "model": model,
                    "weight": 0.7,
                    **params,
                },
            },
        }
    )
    theirs = np.array(mi.render(scene, spp=512), dtype=np.float64)
    geom = sphere_geometry(size)
    frame = torch.stack([geom.tangent, geom.bitangent, geom.normal], -2)
    wo = geom.to_local(torch.tensor([0.0, 0.0, 1.0]))
    ours_scene = Scene(
        "white-sky", size, size, geom.mask, wo, frame, geom.normal, lambda p, d: torch.ones_like(d)
    )
    sampler = PhongMix(27.0, 0.7) if model == "phong" else GGXMix(0.25, 0.7)
    run = render_progressive(ours_scene, torch.from_numpy(w.flat()[None]), sampler, [1024])
    ours = ours_scene.scatter(run.images[-1])[0].double().numpy()
    c = (np.arange(size) + 0.5) / size * 2 - 1
    yy, xx = np.meshgrid(-c, c, indexing="ij")
    inner = np.sqrt(xx**2 + yy**2) < 0.85
    mean_ours, mean_theirs = ours[inner].mean(), theirs[inner].mean()
    assert abs(mean_theirs - mean_ours) <= 0.01 * mean_ours
    assert np.abs(theirs[inner] - ours[inner]).mean() <= 0.06 * mean_ours
    # the comparison can fail: a wrong sampling weight (e.g. a doubled pdf) shifts the mean
    assert abs(0.5 * mean_theirs - mean_ours) > 0.05 * mean_ours


def test_plugin_reads_a_sampling_document(mi, gold, tmp_path):
    import json

    from training.importance.schema import make_document

    _, path = gold
    doc = make_document("ggx", {"alpha": 0.3, "weight": 0.6}, "fitted", "gold-metallic-paint")
    (tmp_path / "s.json").write_text(json.dumps(doc))
    bsdf = mi.load_dict(
        {"type": "nbrdf", "filename": str(path), "sampling": str(tmp_path / "s.json")}
    )
    assert "ggx" in bsdf.to_string() and "0.3" in bsdf.to_string()
    bad = dict(doc, parameters={"alpha": float("nan"), "weight": 0.5})
    (tmp_path / "bad.json").write_text(json.dumps(bad))
    with pytest.raises(Exception, match="alpha"):
        mi.load_dict(
            {"type": "nbrdf", "filename": str(path), "sampling": str(tmp_path / "bad.json")}
        )
