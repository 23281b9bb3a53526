"""RGL measured .bsdf files through Mitsuba 3: finite, positive, reciprocal."""

from __future__ import annotations

import numpy as np
import pytest

from training.formats import FormatError
from training.formats.rgl import RGLMeasured


def directions(n=4000, seed=0):
    v = np.random.default_rng(seed).normal(size=(2, n, 3))
    v[..., 2] = np.abs(v[..., 2]) + 0.05
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    return v[0], v[1]


def test_every_shared_rgl_file_gives_finite_values(shared_data):
    files = sorted((shared_data / "rgl-measured").glob("*.bsdf"))
    assert len(files) == 5
    wi, wo = directions()
    for path in files:
        m = RGLMeasured(path)
        f = m.fr(wi, wo)
        assert f.shape == (len(wi), 3)
        assert np.all(np.isfinite(f)) and np.all(f >= 0), path.name
        assert f.mean() > 1e-3, path.name
        assert m.variant == "llvm_ad_rgb"


def test_reciprocity_and_horizon(shared_data):
    m = RGLMeasured(shared_data / "rgl-measured" / "paper_white_rgb.bsdf")
    wi, wo = directions(2000, seed=1)
    f, g = m.fr(wi, wo), m.fr(wo, wi)
    rel = np.abs(f - g).max(1) / np.maximum(f.max(1), 1e-3)
    assert np.median(rel) < 0.05
    assert np.all(m.fr(-wi, wo) == 0)


def test_paper_white_is_near_lambertian_albedo(shared_data):
    """Directional albedo at normal incidence of white paper: between 0.5 and 1."""
    m = RGLMeasured(shared_data / "rgl-measured" / "paper_white_rgb.bsdf")
    rng = np.random.default_rng(2)
    n = 200_000
    u1, u2 = rng.random(n), rng.random(n)
    r, phi = np.sqrt(u1), 2 * np.pi * u2
    wo = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1 - u1)], -1)  # cosine-weighted
    wi = np.tile([0.0, 0.0, 1.0], (n, 1))
    albedo = (m.fr(wi, wo) * np.pi).mean(0)
    assert np.all(albedo > 0.5) and np.all(albedo < 1.0), albedo


def test_rejects_non_tensor_file(tmp_path):
    p = tmp_path / "x.bsdf"
    p.write_bytes(b"garbage" * 10)
    with pytest.raises(FormatError, match="not a Mitsuba tensor file"):
        RGLMeasured(p)
    with pytest.raises(FormatError, match="no such file"):
        RGLMeasured(tmp_path / "missing.bsdf")
