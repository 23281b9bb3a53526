"""The GLSL analytic LOD candidates (benchmarks.gl_costs) match training.analytic on a real EGL
context, and the timing run measures every candidate."""

from __future__ import annotations

import os

import numpy as np
import pytest
import torch


@pytest.fixture(scope="module")
def renderer(tmp_path_factory):
    os.environ.setdefault("MESA_SHADER_CACHE_DIR", str(tmp_path_factory.mktemp("mesa")))
    from benchmarks.gl_costs import LodRenderer

    r = LodRenderer()
    yield r
    assert r.check() == "GL_NO_ERROR"
    r.release()


@pytest.mark.parametrize("model, rough", [("blinn-phong", 80.0), ("cook-torrance", 0.25)])
def test_analytic_shader_matches_torch(renderer, model, rough):
    from server.render.gl import RenderParams
    from training import analytic
    from training.render import render_directional, sphere_geometry

    kd, ks = (0.3, 0.2, 0.1), (0.5, 0.4, 0.3)
    img = renderer.render_analytic(model, RenderParams(size=48, light_theta=30.0), rough, kd, ks)
    fn = analytic.blinn_phong_fr if model == "blinn-phong" else analytic.cook_torrance_fr
    kd_t, ks_t = torch.tensor(kd, dtype=torch.float64), torch.tensor(ks, dtype=torch.float64)
    ref = render_directional(
        lambda wi, wo: fn(wi, wo, torch.tensor(rough, dtype=torch.float64), kd_t, ks_t),
        sphere_geometry(48, torch.float64),
        30.0,
        0.0,
    ).numpy()
    assert ref.max() > 0.05
    err = np.abs(img - ref)
    assert np.median(err) < 1e-4 and np.percentile(err, 99) < 2e-3 * ref.max() + 1e-4


def test_measure_covers_every_candidate_under_both_cost_models():
    from benchmarks.gl_costs import COST_MODELS, measure
    from training.lod.candidates import all_candidates, every_candidate

    doc = measure(sizes=(16, 24), rounds=2, target_ms=0.0, min_frames=1)
    assert set(doc["candidates"]) == set(every_candidate()) >= set(all_candidates())
    assert doc["gl_error"] == "GL_NO_ERROR" and doc["version"] == 2
    assert set(doc["models"]) == set(COST_MODELS) == {"cold", "warm"}
    for model in COST_MODELS:
        for size in ("16", "24"):
            cands = doc["models"][model]["sizes"][size]["candidates"]
            assert set(cands) == set(every_candidate())
            for v in cands.values():
                assert v["frame_ms"] > 0 and v["shading_ms"] >= 0
                sh = v["shading"]
                assert sh["n"] == 2 and sh["ci95"][0] <= sh["median"] <= sh["ci95"][1]
            assert len(doc["raw_round_ms"][size]["any/zero"]) == 2
    # version-1 layout: the cold model at the first size
    cold16 = doc["models"]["cold"]["sizes"]["16"]["candidates"]
    assert doc["candidates"]["nbrdf-8x8"]["shading_ms"] == cold16["nbrdf-8x8"]["shading_ms"]
    # analytic candidates are one program under both models
    warm16 = doc["models"]["warm"]["sizes"]["16"]["candidates"]
    assert warm16["ggx"]["shading"] == cold16["ggx"]["shading"]
