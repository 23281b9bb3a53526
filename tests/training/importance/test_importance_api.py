"""Schema documents, ``sampling_parameters`` and the convergence renderer."""

from __future__ import annotations

import json

import numpy as np
import pytest
import torch

from training.importance.convergence import curves, render_progressive
from training.importance.samplers import Cosine, GGXMix, PhongMix, UniformHemisphere
from training.importance.scenes import Scene, make_scene
from training.importance.schema import make_document, validate_document
from training.render import sphere_geometry


def test_document_validates_and_rejects_bad_values():
    doc = make_document("phong", {"exponent": 40.0, "weight": 0.5}, "fitted", "chrome")
    json.dumps(doc)
    assert doc["schema"] == "nbrdf-importance-sampling/1" and "h = normalize" in doc["pdf"]
    for params in (
        {"exponent": -1.0, "weight": 0.5},
        {"exponent": 4.0, "weight": 1.5},
        {"exponent": float("nan"), "weight": 0.5},
        {"weight": 0.5},
    ):
        with pytest.raises(ValueError):
            validate_document(dict(doc, parameters=params))
    with pytest.raises(ValueError, match="model"):
        make_document("ward", {"weight": 0.1}, "fitted")


def test_sampling_parameters_of_a_library_material():
    from training.bundle import BUNDLE_DIR
    from training.importance import sampling_parameters

    if not (BUNDLE_DIR / "is_labels.json").is_file():
        pytest.fail("training/default_bundle/is_labels.json is not built (nbrdf is-labels)")
    doc = sampling_parameters("chrome", "phong")
    validate_document(doc)
    assert doc["source"] == "fitted" and doc["parameters"]["exponent"] > 100
    g = sampling_parameters("chrome", "ggx")
    assert g["model"] == "ggx" and g["parameters"]["alpha"] < 0.1
    with pytest.raises(KeyError):
        sampling_parameters("no-such-material", "phong")
    with pytest.raises(ValueError):
        sampling_parameters("../etc/passwd", "phong")
    with pytest.raises(ValueError, match="model"):
        sampling_parameters("chrome", "beckmann")


def test_sampling_parameters_of_a_latent():
    from training.bundle import BUNDLE_DIR, load_bundle
    from training.importance import sampling_parameters

    if not (BUNDLE_DIR / "importance_sampling.pt").is_file():
        pytest.fail("training/default_bundle/importance_sampling.pt is not built (nbrdf train-is)")
    bundle = load_bundle()
    z = bundle.material("chrome").latent
    doc = sampling_parameters(list(map(float, z)), "phong", bundle=bundle)
    assert doc["source"] == "predicted" and doc["flags"]["out_of_distribution"] is False
    assert doc["flags"]["predictor_matches_bundle"] is True, "retrain: nbrdf train-is"
    pred = sampling_parameters("chrome", "phong", source="predicted", bundle=bundle)
    assert pred["parameters"] == doc["parameters"]
    far = sampling_parameters([50.0] * bundle.latent_dim, "ggx", bundle=bundle)
    assert far["flags"]["out_of_distribution"] is True
    validate_document(far)
    with pytest.raises(ValueError, match="NaN"):
        sampling_parameters([float("nan")] * bundle.latent_dim, "phong", bundle=bundle)
    with pytest.raises(ValueError, match="values"):
        sampling_parameters([0.0] * 3, "phong", bundle=bundle)


def _white_sky(size: int) -> Scene:
    geom = sphere_geometry(size)
    frame = torch.stack([geom.tangent, geom.bitangent, geom.normal], -2)
    wo = geom.to_local(torch.tensor([0.0, 0.0, 1.0]))
    return Scene(
        "white", size, size, geom.mask, wo, frame, geom.normal, lambda p, d: torch.ones_like(d)
    )


@pytest.fixture(scope="module")
def two(released_dir):
    from training.formats import keras_h5

    return torch.from_numpy(
        np.stack(
            [
                keras_h5.read(released_dir / f"{n}.h5").flat()
                for n in ("chrome", "gold-metallic-paint", "white-fabric")
            ]
        )
    )


def test_every_sampler_is_unbiased(two):
    """Same image expectation from every sampler (broad-lobed materials: low noise at 4096 spp)."""
    scene = _white_sky(8)
    flat = two[1:]
    k = flat.shape[0]

    def per(v):
        return torch.tensor(v, dtype=torch.float32).view(k, 1, 1)

    ref = render_progressive(
        scene, flat, PhongMix(per([27.0, 20.0]), per([0.7, 0.1])), [4096], seed=1
    ).images[-1]
    for sampler in (Cosine(), UniformHemisphere(), GGXMix(per([0.23, 0.3]), per([0.9, 0.1]))):
        img = render_progressive(scene, flat, sampler, [4096], seed=2).images[-1]
        rel = (img.mean((1, 2)) - ref.mean((1, 2))).abs() / ref.mean((1, 2))
        assert (rel < 0.02).all(), (sampler.name, rel)


def test_model_sampling_converges_faster_on_a_specular_material(two):
    scene = make_scene("sphere-env", 10)
    flat = two[:1]  # chrome
    good = PhongMix(torch.tensor(3000.0), torch.tensor(0.9))
    ref = render_progressive(scene, flat, good, [2048], seed=5).images[-1]
    c_good = curves(render_progressive(scene, flat, good, [1, 4, 16, 64], seed=6), ref)
    c_uni = curves(render_progressive(scene, flat, UniformHemisphere(), [1, 4, 16, 64]), ref)
    assert c_good["rmse"]["mean"][-1] < 0.5 * c_uni["rmse"]["mean"][-1]
    assert c_good["rmse"]["mean"][-1] < c_good["rmse"]["mean"][0]
    assert len(c_good["seconds_per_material"]) == 4


def test_scene_and_level_validation():
    with pytest.raises(ValueError, match="scene"):
        make_scene("cornell", 16)
    with pytest.raises(ValueError, match="size"):
        make_scene("veach", 100000)
    scene = make_scene("veach", 16)
    assert scene.mask.any() and scene.wo[:, 2].min() > 0
    with pytest.raises(ValueError, match="levels"):
        render_progressive(scene, torch.zeros(1, 675), Cosine(), [4, 2])


def test_light_cone_reference_sampler_is_unbiased(two):
    """Veach reference strategy (cosine + cones towards the lights) agrees with cosine alone on
    a diffuse material, and is far less noisy."""
    from training.importance.samplers import Combined

    scene = make_scene("veach", 8)
    flat = two[2:]  # white-fabric
    mixed = Combined([Cosine(), *scene.light_samplers])
    ref = render_progressive(scene, flat, mixed, [2048], seed=3).images[-1]
    cos = render_progressive(scene, flat, Cosine(), [8192], seed=4).images[-1]
    rel = float((cos.mean() - ref.mean()).abs() / ref.mean())
    assert rel < 0.05, rel
    again = render_progressive(scene, flat, mixed, [64], seed=5).images[-1]
    cos64 = render_progressive(scene, flat, Cosine(), [64], seed=6).images[-1]
    assert ((again - ref) ** 2).mean() < 0.25 * ((cos64 - ref) ** 2).mean()
