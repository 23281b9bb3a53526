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


def test_mirror_image_pairs_give_the_same_values(shared_data):
    """Isotropic: mirroring both vectors across the x-z plane (phi_d -> -phi_d) gives the same
    f_r, bit for bit (the adapter evaluates every pair in the phi_d >= 0 half); inputs are not
    modified."""
    from training.conventions import directions_to_angles

    m = RGLMeasured(shared_data / "rgl-measured" / "vch_golden_yellow_rgb.bsdf")
    wi, wo = directions(20_000, seed=3)
    keep = wi.copy(), wo.copy()
    mirror = np.array([1.0, -1.0, 1.0])
    f, g = m.fr(wi, wo), m.fr(wi * mirror, wo * mirror)
    assert np.array_equal(wi, keep[0]) and np.array_equal(wo, keep[1])
    phi_d = np.abs(directions_to_angles(wi, wo)[3])
    inside = (phi_d > 1e-6) & (phi_d < np.pi - 1e-6)
    assert inside.mean() > 0.99 and np.array_equal(f[inside], g[inside])


_HASH_SCRIPT = """
import hashlib, json, sys
from pathlib import Path
if sys.argv[2] == "busy":  # another heap and drjit history before the evaluation
    junk = json.loads(json.dumps({str(i): list(range(i % 50)) for i in range(20000)}))
import numpy as np
from training.fit.sampling import sample_directions
from training.formats.rgl import RGLMeasured
wi, wo = sample_directions(200_000, "rusinkiewicz", 0, False)
mats = [RGLMeasured(p) for p in sorted(Path(sys.argv[1]).glob("*.bsdf"))]
print(" ".join(hashlib.sha256(m.fr(wi, wo).tobytes()).hexdigest()[:12] for m in mats))
"""


def test_values_do_not_depend_on_the_process(shared_data):
    """The same pairs give the same bits in fresh processes with different histories (Mitsuba
    3.9 evaluated the phi_d < 0 half differently from one process to the next)."""
    import subprocess
    import sys

    runs = [
        subprocess.run(
            [sys.executable, "-c", _HASH_SCRIPT, str(shared_data / "rgl-measured"), mode],
            capture_output=True,
            text=True,
            timeout=300,
            check=True,
        ).stdout.split()
        for mode in ("plain", "busy", "busy", "plain")
    ]
    assert len(runs[0]) == 5 and all(r == runs[0] for r in runs), runs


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
