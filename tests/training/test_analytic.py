"""Analytic BRDFs: physics properties, degenerate inputs, numpy/torch agreement, spec parsing."""

from __future__ import annotations

import math

import numpy as np
import pytest
import torch

from training.analytic import (
    GGX,
    MODELS,
    AnisoGGX,
    BlinnPhong,
    CookTorrance,
    Lambert,
    aniso_ggx_d,
    beckmann_d,
    ggx_d,
    ggx_fr,
    parse_spec,
)
from training.brdf import BRDF

MODELS_UNDER_TEST = [
    Lambert(albedo=(0.8, 0.5, 0.2)),
    BlinnPhong(n=40.0, kd=(0.3, 0.2, 0.1), ks=0.2),
    GGX(alpha=0.2, kd=(0.2, 0.1, 0.05), ks=(0.9, 0.6, 0.3)),
    CookTorrance(m=0.25, kd=0.1, ks=0.8),
    AnisoGGX(alpha_x=0.08, alpha_y=0.4, kd=0.1, ks=(0.95, 0.64, 0.54)),
]
IDS = [m.model for m in MODELS_UNDER_TEST]
N_MC = 200_000


def uniform_hemisphere(n: int, seed: int) -> np.ndarray:
    """Uniform directions on the upper hemisphere (pdf 1 / (2 pi))."""
    rng = np.random.default_rng(seed)
    z, phi = rng.random(n), 2 * np.pi * rng.random(n)
    r = np.sqrt(1 - z * z)
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)


def rot_z(w: np.ndarray, angle: np.ndarray) -> np.ndarray:
    c, s = np.cos(angle), np.sin(angle)
    return np.stack([c * w[:, 0] - s * w[:, 1], s * w[:, 0] + c * w[:, 1], w[:, 2]], -1)


def hemisphere_integral(values: np.ndarray) -> tuple[float, float]:
    """Monte Carlo estimate and standard error of the integral over uniform samples."""
    est = 2 * np.pi * values
    return float(est.mean()), float(est.std() / math.sqrt(len(est)))


@pytest.mark.parametrize("model", MODELS_UNDER_TEST, ids=IDS)
def test_protocol_name_and_shape(model):
    assert isinstance(model, BRDF)
    assert model.name == model.spec()
    assert model.anisotropic == isinstance(model, AnisoGGX)
    wi, wo = uniform_hemisphere(64, 1), uniform_hemisphere(64, 2)
    f = model.fr(wi, wo)
    assert isinstance(f, np.ndarray) and f.shape == (64, 3) and f.dtype == np.float64
    assert np.all(f >= 0) and np.all(np.isfinite(f))


def test_lambert_is_albedo_over_pi():
    wi, wo = uniform_hemisphere(1000, 3), uniform_hemisphere(1000, 4)
    f = Lambert(albedo=(0.8, 0.5, 0.2)).fr(wi, wo)
    np.testing.assert_allclose(f, np.broadcast_to(np.array([0.8, 0.5, 0.2]) / np.pi, f.shape))


@pytest.mark.parametrize("model", MODELS_UNDER_TEST, ids=IDS)
def test_reciprocity(model):
    wi, wo = uniform_hemisphere(20_000, 5), uniform_hemisphere(20_000, 6)
    np.testing.assert_allclose(model.fr(wi, wo), model.fr(wo, wi), rtol=1e-12, atol=1e-12)


@pytest.mark.parametrize("model", MODELS_UNDER_TEST, ids=IDS)
def test_rotation_about_normal(model):
    wi, wo = uniform_hemisphere(20_000, 7), uniform_hemisphere(20_000, 8)
    wo[:1000] = wi[:1000] * [-1, -1, 1] + [0.01, 0, 0]  # near the mirror peak
    wo = wo / np.linalg.norm(wo, axis=-1, keepdims=True)
    angle = np.random.default_rng(9).uniform(0, 2 * np.pi, len(wi))
    f, f_rot = model.fr(wi, wo), model.fr(rot_z(wi, angle), rot_z(wo, angle))
    if model.anisotropic:
        assert np.max(np.abs(f - f_rot) / (f + 1e-9)) > 0.5
    else:
        np.testing.assert_allclose(f_rot, f, rtol=1e-9, atol=1e-12)


def test_aniso_ggx_equals_ggx_when_isotropic():
    wi, wo = uniform_hemisphere(20_000, 10), uniform_hemisphere(20_000, 11)
    a = AnisoGGX(alpha_x=0.3, alpha_y=0.3, kd=0.2, ks=(0.9, 0.5, 0.1))
    g = GGX(alpha=0.3, kd=0.2, ks=(0.9, 0.5, 0.1))
    np.testing.assert_allclose(a.fr(wi, wo), g.fr(wi, wo), rtol=1e-10)
    h = uniform_hemisphere(1000, 12)
    np.testing.assert_allclose(aniso_ggx_d(h, 0.3, 0.3), ggx_d(h, 0.3), rtol=1e-10)


def directional_albedo(model, theta_i: float, seed: int) -> tuple[np.ndarray, np.ndarray]:
    """Per-channel integral of f cos(theta_o) over wo, and its Monte Carlo standard error."""
    wo = uniform_hemisphere(N_MC, seed)
    wi = np.broadcast_to([math.sin(theta_i), 0.0, math.cos(theta_i)], wo.shape).copy()
    est = 2 * np.pi * model.fr(wi, wo) * wo[:, 2:3]
    return est.mean(0), est.std(0) / math.sqrt(N_MC)


WHITEISH = [
    Lambert(albedo=0.97),
    # (n+2)/(2 pi) normalises the h-lobe, not the albedo: specular albedo ~ 3.7 ks at n = 50
    BlinnPhong(n=50.0, kd=0.5, ks=0.12),
    GGX(alpha=0.3, kd=0.1, ks=0.85),
    CookTorrance(m=0.3, kd=0.1, ks=0.85),
    AnisoGGX(alpha_x=0.2, alpha_y=0.5, kd=0.1, ks=0.85),
]
MIRRORS = [GGX(alpha=0.3, kd=0, ks=1), CookTorrance(m=0.2, kd=0, ks=1), AnisoGGX(0.2, 0.5, 0, 1)]


@pytest.mark.parametrize("model", WHITEISH, ids=[m.model for m in WHITEISH])
@pytest.mark.parametrize("theta_deg", [0, 30, 60, 80])
def test_energy_conservation(model, theta_deg):
    """Directional albedo <= 1, tolerance 4 Monte Carlo standard errors (200k samples)."""
    albedo, err = directional_albedo(model, math.radians(theta_deg), seed=theta_deg)
    assert np.all(albedo <= 1 + 4 * err), (albedo, err)
    assert np.all(albedo > 0.5)


@pytest.mark.parametrize("model", MIRRORS, ids=[m.model for m in MIRRORS])
def test_white_microfacet_albedo(model):
    """F0 = 1, no diffuse: single-scattering albedo <= 1 at all angles, close to 1 at normal."""
    for theta_deg in (0, 45, 70, 85, 89):
        albedo, err = directional_albedo(model, math.radians(theta_deg), seed=100 + theta_deg)
        assert np.all(albedo <= 1 + 4 * err), (theta_deg, albedo, err)
        if theta_deg == 0:
            assert np.all(albedo > 0.8), albedo


@pytest.mark.parametrize(
    "d",
    [
        lambda h: ggx_d(h, 0.3),
        lambda h: ggx_d(h, 0.6),
        lambda h: beckmann_d(h, 0.3),
        lambda h: aniso_ggx_d(h, 0.25, 0.5),
        lambda h: (50 + 2) / (2 * np.pi) * h[:, 2] ** 50,  # the Blinn-Phong normalisation
    ],
    ids=["ggx-0.3", "ggx-0.6", "beckmann-0.3", "aniso-ggx", "blinn-phong-50"],
)
def test_distribution_normalisation(d):
    """Integral of D(h) cos(theta_h) over the hemisphere of h is 1 (Monte Carlo, 5 sigma)."""
    h = uniform_hemisphere(N_MC, 13)
    est, err = hemisphere_integral(d(h) * h[:, 2])
    assert abs(est - 1) < max(5 * err, 1e-3), (est, err)


def degenerate_directions() -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Awkward (wi, wo) pairs and whether each should be 0 (some direction not above)."""
    s = math.sqrt(0.5)
    rows = [
        ((0, 0, 1), (0, 0, 1), False),  # normal incidence, wi = wo
        ((s, 0, s), (s, 0, s), False),  # wi = wo off-normal
        ((s, 0, s), (-s, 0, s), False),  # mirror configuration
        ((1, 0, 0), (0, 0, 1), True),  # exactly grazing wi
        ((0, 0, 1), (0, 1, 0), True),  # exactly grazing wo
        ((1, 0, 0), (-1, 0, 0), True),  # grazing and opposite: wi + wo = 0
        ((1, 0, 0), (1, 0, 0), True),  # grazing, wi = wo
        ((1, 0, 1e-9), (-1, 0, 1e-9), False),  # almost grazing, opposite
        ((0, 0, -1), (0, 0, 1), True),  # below the horizon
        ((s, 0, -s), (s, 0, -s), True),
        ((0.6, 0, 0.8), (0, 0.6, -0.8), True),
    ]
    wi = np.array([r[0] for r in rows], dtype=np.float64)
    wo = np.array([r[1] for r in rows], dtype=np.float64)
    wi /= np.linalg.norm(wi, axis=-1, keepdims=True)
    wo /= np.linalg.norm(wo, axis=-1, keepdims=True)
    return wi, wo, np.array([r[2] for r in rows])


@pytest.mark.parametrize("model", MODELS_UNDER_TEST, ids=IDS)
def test_degenerate_directions_finite(model):
    wi, wo, zero = degenerate_directions()
    for a, b in ((wi, wo), (wo, wi)):
        f = model.fr(a, b)
        assert np.all(np.isfinite(f)) and np.all(f >= 0), f
        assert np.all(f[zero] == 0)
        assert np.all(f[~zero] > 0)
    f32 = model.fr(torch.tensor(wi, dtype=torch.float32), torch.tensor(wo, dtype=torch.float32))
    assert f32.dtype == torch.float32 and torch.isfinite(f32).all()


@pytest.mark.parametrize("model", MODELS_UNDER_TEST, ids=IDS)
def test_numpy_torch_agree(model):
    wi, wo = uniform_hemisphere(5000, 14), uniform_hemisphere(5000, 15)
    wi[-1], wo[-1] = (0, 0, 1), (0, 0, 1)
    wi[-2], wo[-2] = (0, 0, -1), (0, 0, 1)
    f_np = model.fr(wi, wo)
    f_t = model.fr(torch.from_numpy(wi), torch.from_numpy(wo))
    assert isinstance(f_t, torch.Tensor) and f_t.dtype == torch.float64
    np.testing.assert_allclose(f_t.numpy(), f_np, rtol=1e-12, atol=1e-14)


@pytest.mark.parametrize("name", list(MODELS))
def test_torch_gradients_finite(name):
    """Gradients w.r.t. all parameters exist and are finite, also with degenerate directions."""
    cls = MODELS[name]
    model = cls()
    params = {
        k: torch.tensor(v, dtype=torch.float64, requires_grad=True)
        for k, v in model.params().items()
    }
    wi_d, wo_d, _ = degenerate_directions()
    wi = torch.from_numpy(np.concatenate([uniform_hemisphere(500, 16), wi_d]))
    wo = torch.from_numpy(np.concatenate([uniform_hemisphere(500, 17), wo_d]))
    f = cls._fn(wi, wo, *params.values())
    assert f.shape == (len(wi), 3)
    f.sum().backward()
    for k, p in params.items():
        assert p.grad is not None and torch.isfinite(p.grad).all(), (k, p.grad)
    roughness = {"ggx": "alpha", "cook-torrance": "m", "aniso-ggx": "alpha_y", "blinn-phong": "n"}
    if name in roughness:
        assert params[roughness[name]].grad.abs().sum() > 0


def test_torch_fit_step_on_alpha():
    """A torch optimiser can move alpha towards the value that generated the data."""
    wi = torch.from_numpy(uniform_hemisphere(4000, 18))
    wo = torch.from_numpy(uniform_hemisphere(4000, 19))
    target = ggx_fr(wi, wo, 0.3, 0.1, 0.9)
    alpha = torch.tensor(0.5, dtype=torch.float64, requires_grad=True)
    opt = torch.optim.Adam([alpha], lr=0.02)
    for _ in range(60):
        opt.zero_grad()
        loss = ((ggx_fr(wi, wo, alpha, 0.1, 0.9) - target) ** 2).mean()
        loss.backward()
        opt.step()
    assert abs(alpha.item() - 0.3) < 0.1


@pytest.mark.parametrize(
    "spec, canonical",
    [
        ("ggx:alpha=0.1,kd=0.2/0.1/0.05,ks=0.8", "ggx:alpha=0.1,kd=0.2/0.1/0.05,ks=0.8"),
        ("lambert:albedo=0.5", "lambert:albedo=0.5"),
        ("blinn-phong:n=50,kd=0.5,ks=0.1/0.2/0.3", "blinn-phong:n=50,kd=0.5,ks=0.1/0.2/0.3"),
        (" Cook-Torrance : ks = 0.9 , m=0.2 ", "cook-torrance:m=0.2,kd=0.5,ks=0.9"),
        (
            "aniso-ggx:alpha_x=0.05,alpha_y=0.3,kd=0.3/0.3/0.3",
            "aniso-ggx:alpha_x=0.05,alpha_y=0.3,kd=0.3,ks=0.04",
        ),
    ],
)
def test_parse_spec_round_trip(spec, canonical):
    model = parse_spec(spec)
    assert model.spec() == canonical and model.name == canonical
    assert parse_spec(model.spec()) == model
    assert type(model)(**model.params()) == model


def test_parse_spec_values():
    m = parse_spec("aniso-ggx:alpha_x=0.05,alpha_y=0.3,kd=0.2/0.1/0.05,ks=0.8")
    assert isinstance(m, AnisoGGX) and m.anisotropic
    assert m.params() == {"alpha_x": 0.05, "alpha_y": 0.3, "kd": (0.2, 0.1, 0.05), "ks": (0.8,) * 3}
    assert parse_spec("ggx:alpha=1e-3").alpha == 0.001


@pytest.mark.parametrize(
    "spec, fragment",
    [
        ("phong:n=10", "'phong'"),
        ("ggx:beta=0.1", "'beta'"),
        ("ggx:alpha=abc", "alpha='abc'"),
        ("ggx:alpha=", "alpha=''"),
        ("ggx:alpha=nan", "alpha='nan' is not a number"),
        ("lambert:albedo=inf", "albedo='inf' is not a number"),
        ("lambert", "give its parameters, e.g. lambert:albedo=0.5"),
        ("ggx:alpha=0.1,,", "empty parameter"),
        ("ggx:alpha=1_0", "alpha='1_0' is not a number"),
        ("ggx:alpha=+0.1", "alpha='+0.1' is not a number"),
        ("ggx:alpha=0", "alpha must be finite and > 0"),
        ("cook-torrance:m=-0.1", "m must be"),
        ("aniso-ggx:alpha_y=-1", "alpha_y must be"),
        ("ggx:kd=0.1/-0.2/0.3", "kd must be finite and in [0, 1], got -0.2"),
        ("ggx:ks=1.5", "ks must be"),
        ("blinn-phong:n=-1", "n must be"),
        ("ggx:kd=0.1/0.2", "kd needs 1 or 3 values, got (0.1, 0.2)"),
        ("ggx:alpha=0.1/0.2/0.3", "alpha needs one number"),
        ("ggx:alpha", "key=value"),
        ("ggx:alpha=0.1,alpha=0.2", "'alpha' given twice"),
    ],
)
def test_parse_spec_rejects(spec, fragment):
    with pytest.raises(ValueError) as exc:
        parse_spec(spec)
    assert fragment in str(exc.value)


def test_constructor_validates():
    with pytest.raises(ValueError, match="alpha"):
        GGX(alpha=-0.1)
    with pytest.raises(ValueError, match="kd needs 1 or 3"):
        GGX(kd=(0.1, 0.2))
    with pytest.raises(ValueError, match="alpha needs one number"):
        GGX(alpha=(0.1, 0.2, 0.3))
