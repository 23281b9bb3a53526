"""``nbrdf lod-table`` on one material with a tiny recipe, then ``nbrdf bench`` regenerating
every chart from the saved results in a tmp dir; the precomputed views equal training.render."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import numpy as np
import pytest

from tests.support import REPO

NBRDF = str(Path(sys.executable).with_name("nbrdf"))


def _data_or_skip() -> Path:
    d = REPO / "data"
    if not (d / "nbrdf" / "merl").is_dir():
        pytest.skip("fetched data not found (run `make data`)")
    return d


def test_views_equal_training_render():
    import torch

    from training.analytic import GGX
    from training.evaluate.protocol import torch_fr
    from training.lod.views import ViewSet
    from training.render import render_directional, render_environment, sphere_geometry

    brdf = GGX(alpha=0.2, kd=(0.3, 0.2, 0.1), ks=(0.5, 0.5, 0.5))
    imgs = ViewSet((12, 20), (0.0, 60.0), 4).render(brdf)
    for px in (12, 20):
        g = sphere_geometry(px, torch.float64)
        env = render_environment(torch_fr(brdf), g, 4).numpy()
        d60 = render_directional(torch_fr(brdf), g, 60.0, 0.0).numpy()
        np.testing.assert_allclose(imgs[px]["env"], env, rtol=1e-10, atol=1e-12)
        np.testing.assert_allclose(imgs[px]["dir_60"], d60, rtol=1e-10, atol=1e-12)
        assert imgs[px]["env"].max() > 0.01


def _run(*args: str) -> subprocess.CompletedProcess:
    r = subprocess.run([NBRDF, *args], cwd=REPO, capture_output=True, text=True, timeout=240)
    assert r.returncode == 0, r.stderr[-2000:]
    return r


def test_table_then_bench_regenerates_charts(tmp_path):
    data = _data_or_skip()
    res = tmp_path / "results"
    _run(
        "lod-table",
        "alumina-oxide",
        "--data-dir",
        str(data),
        "--out",
        str(res / "lod_table.json"),
        "--weights",
        str(res / "lod_weights.npz"),
        "--samples",
        "3000",
        "--epochs",
        "1",
        "--analytic-steps",
        "3",
        "--pixels",
        "16",
        "32",
    )
    table = json.loads((res / "lod_table.json").read_text())
    entry = table["materials"]["alumina-oxide"]
    assert entry["reference"] == "teacher" and not entry["anisotropic"]
    full = entry["candidates"]["nbrdf-21x21"]["scores"]["32"]["directional"]
    assert full["ssim"] == pytest.approx(1.0) and full["mae"] == pytest.approx(0.0, abs=1e-9)
    small = entry["candidates"]["nbrdf-4x4"]["scores"]["32"]["directional"]
    assert 0 < small["mae"] and small["ssim"] < 1
    assert "nbrdf-4x4" in table["runs"][0]["command"] or "lod-table" in table["runs"][0]["command"]
    w = np.load(res / "lod_weights.npz")
    assert w["alumina-oxide/nbrdf-8x8"].shape == (6 * 8 + 8 + 8 * 8 + 8 + 8 * 3 + 3,)
    # a second run skips materials already in the table
    assert (
        "already in"
        in _run(
            "lod-table",
            "alumina-oxide",
            "--out",
            str(res / "lod_table.json"),
            "--weights",
            str(res / "lod_weights.npz"),
        ).stdout
    )
    # the anisotropic analytic materials, merged into the same table (tiny recipe)
    _run(
        "lod-table",
        "--aniso",
        "--out",
        str(res / "lod_table.json"),
        "--weights",
        str(res / "lod_weights.npz"),
        "--samples",
        "2000",
        "--epochs",
        "1",
        "--analytic-steps",
        "3",
        "--pixels",
        "16",
        "32",
        "--widths",
        "4",
    )
    table = json.loads((res / "lod_table.json").read_text())
    assert "alumina-oxide" in table["materials"]
    w = np.load(res / "lod_weights.npz")
    for name in ("aniso-ggx-strong", "aniso-ggx-near-iso"):
        e = table["materials"][name]
        assert (
            e["reference"] == "analytic" and e["anisotropic"] and e["full"] == "nbrdf-21x21-aniso"
        )
        assert e["reference_source"].startswith("aniso-ggx:")
        assert set(e["candidates"]) == {
            "blinn-phong",
            "ggx",
            "cook-torrance",
            "nbrdf-4x4",
            "nbrdf-21x21",
            "nbrdf-4x4-aniso",
            "nbrdf-21x21-aniso",
        }
        assert e["candidates"]["nbrdf-4x4-aniso"]["samples"] == 5 * 2000
        assert not e["candidates"]["nbrdf-4x4"]["anisotropic"]
        assert w[f"{name}/nbrdf-21x21-aniso"].shape == (675,)
    ggx = {
        n: 1 - table["materials"][n]["candidates"]["ggx"]["scores"]["32"]["environment"]["ssim"]
        for n in ("aniso-ggx-strong", "aniso-ggx-near-iso")
    }
    assert ggx["aniso-ggx-near-iso"] < ggx["aniso-ggx-strong"]  # isotropic GGX fits one only
    (res / "lod_gl_timing.json").write_text(
        json.dumps(
            {
                "renderer": "test",
                "repeats": 1,
                "candidates": {
                    "ggx": {"shading_ms": 0.1, "frame_ms": 1.0},
                    "nbrdf-21x21": {"shading_ms": 5.0, "frame_ms": 6.0},
                },
            }
        )
    )
    out = _run("bench", "--results", str(res)).stdout
    for name in (
        "speed_accuracy.png",
        "speed_accuracy_materials.png",
        "speed_accuracy_library.png",
        "lod_savings.png",
        "lod_savings_library.png",
        "lod_aniso.png",
    ):
        p = res / name
        assert p.read_bytes()[:4] == b"\x89PNG" and name in out
    sav = json.loads((res / "lod_savings.json").read_text())
    assert sav["materials"] == 1 and all(r["memory_ratio"] <= 1 for r in sav["settings"])
    # alumina-oxide is in the sample scene and the library; the analytic entries in neither
    assert sav["scenes"]["library"]["materials"] == 1
    assert sav["scenes"]["sample"]["settings"] == sav["settings"]
    # both cost models; this version-1 GL file has cold costs only
    assert set(sav["cost_models"]) == {"cold", "warm"} and sav["cost_model"] == "cold"
    row = sav["settings"][0]
    assert row["gl_ratio_by_model"]["cold"] == row["gl_ratio"]
    assert row["gl_ratio_by_model"]["warm"] is None
    ani = json.loads((res / "lod_aniso.json").read_text())["materials"]
    assert set(ani) == {"aniso-ggx-strong", "aniso-ggx-near-iso"}
    assert all(c["input"] in ("hd6", "hd6-aniso") for m in ani.values() for c in m["choices"])
    assert not (res / "manifest.json").exists()  # only the shipped folder keeps a manifest
    (res / "speed_accuracy.png").unlink()
    _run("bench", "--results", str(res))
    assert (res / "speed_accuracy.png").is_file()


def test_bench_without_table_is_a_clear_error(tmp_path):
    r = subprocess.run(
        [NBRDF, "bench", "--results", str(tmp_path)],
        cwd=REPO,
        capture_output=True,
        text=True,
        timeout=60,
    )
    assert r.returncode == 1 and "no LOD table" in r.stderr


def test_shipped_lod_data_matches_its_manifest():
    from training.lod import manifest
    from training.paths import LOD_DIR

    assert manifest.check(LOD_DIR) == []
    files = manifest.read(LOD_DIR)["files"]
    assert {"lod_table.json", "lod_weights.npz", "lod_costs.json", "lod_gl_timing.json"} <= set(
        files
    )
    assert all(entry["command"].startswith("nbrdf ") for entry in files.values())
