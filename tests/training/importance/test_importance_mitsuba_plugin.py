"""The ``nbrdf`` Mitsuba plugin's contract with Mitsuba: variants, ``ctx``, flags, parameters and
their gradients, Mitsuba's own chi^2 sampler test, and inverse rendering through the decoder."""

from __future__ import annotations

import numpy as np
import pytest

mitsuba = pytest.importorskip("mitsuba")

MATERIAL = "gold-metallic-paint"


@pytest.fixture(scope="module")
def gold_path(tmp_path_factory):
    from training.formats import save_weights
    from training.library import Library

    path = tmp_path_factory.mktemp("mi") / f"{MATERIAL}.nbrdf.json"
    save_weights(Library().load(MATERIAL), path)
    return str(path)


@pytest.fixture
def variant():
    """Set a variant for one test (``variant("scalar_rgb")``); the previous one comes back."""
    from training.importance.mitsuba_plugin import _mitsuba

    mi = _mitsuba()
    before = mi.variant()

    def use(name):
        mi.set_variant(name)
        return mi

    yield use
    mi.set_variant(before or "llvm_ad_rgb")


@pytest.fixture
def mi(variant):
    from training.importance.mitsuba_plugin import register

    variant("llvm_ad_rgb")
    return register()


def _sphere(mi, bsdf, size, integrator="direct"):
    from training.importance.mitsuba_inverse import sphere_scene

    return mi.load_dict(sphere_scene(mi, bsdf, size, integrator))


# --- variants ----------------------------------------------------------------------------
@pytest.mark.parametrize("name", ["scalar_rgb", "llvm_ad_rgb"])
def test_register_keeps_the_users_variant_and_renders(variant, gold_path, name):
    from training.importance.mitsuba_plugin import register

    mi = variant(name)
    assert register() is mi and mi.variant() == name
    scene = _sphere(mi, {"type": "nbrdf", "filename": gold_path, "model": "ggx"}, 16)
    img = np.array(mi.render(scene, spp=16, seed=1), np.float64)
    assert mi.variant() == name
    assert img.shape == (16, 16, 3) and np.isfinite(img).all() and img.mean() > 1e-3
    if name == "scalar_rgb":  # the vectorised network's image (noise: pixel jitter only)
        llvm = variant("llvm_ad_rgb")
        register()
        bsdf = {"type": "nbrdf", "filename": gold_path, "model": "ggx"}
        ref = np.array(llvm.render(_sphere(llvm, bsdf, 16), spp=16, seed=1))
        assert np.abs(img.mean() - ref.mean()) <= 0.08 * ref.mean()


@pytest.mark.parametrize("name", ["scalar_spectral", "llvm_ad_mono"])
def test_non_rgb_variant_is_refused_by_name(variant, name):
    from training.importance.mitsuba_plugin import register

    mi = variant(name)
    with pytest.raises(ValueError, match=rf"RGB variant.*{name}"):
        register()
    assert mi.variant() == name


# --- ctx and flags -------------------------------------------------------------------------
def _dirs(rng, n, z_sign=1.0):
    v = rng.normal(size=(n, 3))
    v[:, 2] = z_sign * (np.abs(v[:, 2]) + 1e-2)
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _vec(mi, a):
    return mi.Vector3f(*(a[:, c].astype(np.float32) for c in range(3)))


def _queries(mi, bsdf, ctx, wi, wo, n):
    import drjit as dr

    si = dr.zeros(mi.SurfaceInteraction3f, n)
    si.wi = _vec(mi, wi)
    rng = np.random.default_rng(3)
    s1 = mi.Float(rng.random(n).astype(np.float32))
    s2 = mi.Point2f(*(rng.random((2, n)).astype(np.float32)))
    bs, weight = bsdf.sample(ctx, si, s1, s2)
    return (
        np.array(bsdf.eval(ctx, si, _vec(mi, wo))).T * np.ones((n, 1)),
        np.array(bsdf.pdf(ctx, si, _vec(mi, wo))) * np.ones(n),
        np.array(weight).T * np.ones((n, 1)),
    )


def test_flags_and_component_selection(mi, gold_path):
    bsdf = mi.load_dict({"type": "nbrdf", "filename": gold_path})
    F = mi.BSDFFlags
    assert bsdf.component_count() == 1
    assert bsdf.flags() == int(F.GlossyReflection | F.FrontSide | F.NonSymmetric)
    rng = np.random.default_rng(0)
    n = 256
    wi, wo = _dirs(rng, n), _dirs(rng, n)
    on = _queries(mi, bsdf, mi.BSDFContext(), wi, wo, n)
    assert all(np.abs(v).max() > 0 for v in on)
    glossy = mi.BSDFContext()
    glossy.type_mask = +F.GlossyReflection
    for a, b in zip(_queries(mi, bsdf, glossy, wi, wo, n), on):
        np.testing.assert_array_equal(a, b)
    diffuse_only = mi.BSDFContext()
    diffuse_only.type_mask = +F.DiffuseReflection
    other_component = mi.BSDFContext()
    other_component.component = 1
    for ctx in (diffuse_only, other_component):
        assert all(np.abs(v).max() == 0 for v in _queries(mi, bsdf, ctx, wi, wo, n))
    # front side only: a viewer below the surface sees nothing
    back = _queries(mi, bsdf, mi.BSDFContext(), _dirs(rng, n, -1.0), wo, n)
    assert all(np.abs(v).max() == 0 for v in back)


def test_importance_mode_swaps_light_and_viewer(mi, gold_path):
    """Radiance mode: eval(si.wi = view, wo = light) = f(light, view) cos(light); importance
    mode (light tracing): eval(si.wi = light, wo = view) = f(light, view) cos(view)."""
    bsdf = mi.load_dict({"type": "nbrdf", "filename": gold_path})
    rng = np.random.default_rng(1)
    n = 512
    light, view = _dirs(rng, n), _dirs(rng, n)
    radiance = _queries(mi, bsdf, mi.BSDFContext(), view, light, n)[0] / light[:, 2:]
    imp = mi.BSDFContext(mi.TransportMode.Importance)
    importance = _queries(mi, bsdf, imp, light, view, n)[0] / view[:, 2:]
    np.testing.assert_allclose(importance, radiance, rtol=1e-4, atol=1e-6)
    swapped = _queries(mi, bsdf, mi.BSDFContext(), light, view, n)[0] / view[:, 2:]
    assert np.abs(swapped - radiance).max() > 1e-3 * np.abs(radiance).max()  # not reciprocal


# --- chi^2: Mitsuba's own sampler test ------------------------------------------------------
@pytest.mark.parametrize("theta_deg", [10, 45, 75])
@pytest.mark.parametrize("model", ["phong", "ggx", "cosine"])
def test_sampler_passes_mitsubas_chi2(mi, gold_path, model, theta_deg):
    import mitsuba.chi2 as chi2

    shape = {"phong": {"exponent": 27.0}, "ggx": {"alpha": 0.25}, "cosine": {}}[model]
    t = np.radians(theta_deg)
    wi = [float(np.sin(t)), 0.0, float(np.cos(t))]
    bsdf = {"type": "nbrdf", "filename": gold_path, "model": model, "weight": 0.7, **shape}
    sample, pdf = chi2.BSDFAdapter("nbrdf", bsdf, wi=wi)
    test = chi2.ChiSquareTest(
        domain=chi2.SphericalDomain(), sample_func=sample, pdf_func=pdf, sample_dim=3,
        sample_count=200_000, res=51,
    )  # fmt: skip
    assert test.run(), test.messages


# --- parameters and gradients -------------------------------------------------------------
def test_traverse_exposes_weights_and_latent(mi, gold_path):
    from training.bundle import load_bundle

    params = mi.traverse(mi.load_dict({"type": "nbrdf", "filename": gold_path}))
    assert list(params.keys()) == ["weights"] and len(params["weights"]) == 675
    bundle = load_bundle()
    bsdf = mi.load_dict({"type": "nbrdf", "material": MATERIAL})
    params = mi.traverse(bsdf)
    assert set(params.keys()) == {"weights", "latent"}
    np.testing.assert_allclose(params["latent"], bundle.material(MATERIAL).latent)
    np.testing.assert_allclose(
        params["weights"], bundle.decode(bundle.material(MATERIAL).latent[None])[0], atol=1e-6
    )
    # a new latent is decoded again (parameters_changed)
    other = bundle.material("blue-acrylic").latent
    params["latent"] = mi.Float(other)
    params.update()
    np.testing.assert_allclose(
        mi.traverse(bsdf)["weights"], bundle.decode(other[None])[0], atol=1e-6
    )


def test_prb_gradient_reaches_the_latent_and_matches_finite_differences(mi):
    """d(mean image)/d(latent) from a prb render (Dr.Jit -> torch decoder via dr.wrap) against
    a central difference along the gradient's own direction. Delta lights, so the only noise
    is pixel jitter: the difference renders with the seed of the gradient pass (``seed_grad``),
    and the loss is linear in the image, so the primal seed does not enter the gradient."""
    import drjit as dr

    scene = _sphere(mi, {"type": "nbrdf", "material": MATERIAL}, 24, "prb")
    params = mi.traverse(scene)
    key = "shape.bsdf.latent"
    z0 = np.array(params[key])

    def loss_at(z, grad=False):
        params[key] = mi.Float(z.astype(np.float32))
        if grad:
            dr.enable_grad(params[key])
        params.update()
        seeds = {"seed": 5, "seed_grad": 6} if grad else {"seed": 6}
        img = mi.render(scene, params, spp=2, **seeds)
        loss = dr.mean(img, axis=None)
        if grad:
            dr.backward(loss)
            return np.array(dr.grad(params[key]))
        return float(loss.array[0])

    g = loss_at(z0, grad=True)
    assert np.isfinite(g).all() and np.linalg.norm(g) > 0
    v = g / np.linalg.norm(g)
    eps = 0.02
    fd = (loss_at(z0 + eps * v) - loss_at(z0 - eps * v)) / (2 * eps)
    assert fd == pytest.approx(float(g @ v), rel=0.15)


# --- inverse rendering ----------------------------------------------------------------------
def test_inverse_rendering_recovers_a_material(mi):
    """From blue-acrylic's latent to gold-metallic-paint's image: 40 Adam steps at 32 x 32,
    4 spp, one directional light. The relative RMSE starts near 0.9 (0.13 at the end when
    written); it must fall at least four-fold and end below 0.25."""
    from training.importance.mitsuba_inverse import InverseConfig, recover_latent

    run = recover_latent(InverseConfig(target=MATERIAL, start="blue-acrylic", steps=40))
    assert len(run.errors) == 41
    assert run.errors[0] > 0.8
    assert run.errors[-1] <= 0.25 * run.errors[0]
    assert run.errors[-1] < 0.25
