"""GET /api/materials/{name}/lod and /api/benchmarks against the real app (real catalog,
real EGL context in the lifespan), on a small results folder written here."""

from __future__ import annotations

import json

import pytest

from training.lod.candidates import FULL, all_candidates
from training.lod.selector import NO_TABLE


def _entry(loss: dict[str, float]) -> dict:
    cands = {}
    for n, v in loss.items():
        m = {"ssim": 1.0 - v, "mae": v}
        cands[n] = {
            "scores": {str(px): {"directional": m, "environment": m} for px in (32, 64, 128, 256)}
        }
    return {"reference": "teacher", "anisotropic": False, "candidates": cands}


@pytest.fixture(scope="module")
def results(client, tmp_path_factory):
    d = tmp_path_factory.mktemp("results")
    names = list(all_candidates())
    loss = {n: 0.05 for n in names}
    loss.update({"nbrdf-12x12": 0.003, FULL: 0.0})
    aniso = _entry({**loss, "nbrdf-12x12": 0.05, "nbrdf-8x8-aniso": 0.004})
    aniso.update(reference="analytic", anisotropic=True, full="nbrdf-21x21-aniso")
    aniso["candidates"]["nbrdf-21x21-aniso"] = aniso["candidates"][FULL]
    mats = {"brass": _entry(loss), "aniso-ggx-strong": aniso}
    (d / "lod_table.json").write_text(json.dumps({"materials": mats}))
    gl = {
        "renderer": "test",
        "candidates": {
            n: {"shading_ms": float(i + 1), "frame_ms": i + 2.0} for i, n in enumerate(names)
        },
    }
    (d / "lod_gl_timing.json").write_text(json.dumps(gl))
    from PIL import Image

    Image.new("RGB", (4, 4)).save(d / "speed_accuracy.png")
    client.app.state.lod_results_dir = d
    yield d
    del client.app.state.lod_results_dir


def test_lod_choice_and_reasons(client, results):
    r = client.get("/api/materials/brass/lod", params={"pixels": 64, "budget": 0.005})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["choice"]["candidate"] == "nbrdf-12x12"
    assert body["input"] == "hd6" and body["table"] is True
    assert len(body["candidates"]) == len(all_candidates())
    assert all(c["input"] == "hd6" for c in body["candidates"])
    verdicts = {c["candidate"]: c["meets_budget"] for c in body["candidates"]}
    assert verdicts["ggx"] is False and verdicts[FULL] is True
    assert "cheapest" in body["reason"]
    loose = client.get("/api/materials/brass/lod", params={"pixels": 64, "budget": 0.1}).json()
    assert loose["choice"]["candidate"] == body["candidates"][0]["candidate"]


def test_analytic_aniso_entry_outside_the_catalog(client, results):
    """An anisotropic analytic material of the table (not a catalog material) is answered;
    the hd6-aniso network is chosen where only it meets the budget, at its iso twin's cost."""
    r = client.get("/api/materials/aniso-ggx-strong/lod", params={"pixels": 64, "budget": 0.005})
    assert r.status_code == 200, r.text
    body = r.json()
    assert body["choice"]["candidate"] == "nbrdf-8x8-aniso" and body["input"] == "hd6-aniso"
    assert body["anisotropic"] and body["full"] == "nbrdf-21x21-aniso"
    assert body["choice"]["gl_ms"] == next(
        c["gl_ms"] for c in body["candidates"] if c["candidate"] == "nbrdf-8x8"
    )
    assert body["candidates"][-1]["candidate"] == "nbrdf-21x21-aniso"
    assert client.get("/api/materials/aniso-ggx-other/lod").status_code == 404


def test_material_without_table_gets_full(client, results):
    r = client.get("/api/materials/steel/lod", params={"pixels": 32, "budget": 0.01})
    assert r.status_code == 200
    assert r.json()["choice"]["candidate"] == FULL and r.json()["reason"] == NO_TABLE


@pytest.mark.parametrize(
    "params",
    [
        {"budget": "nan"},
        {"budget": "-0.1"},
        {"budget": "inf"},
        {"budget": "2"},
        {"pixels": "0"},
        {"pixels": "abc"},
        {"pixels": "99999999"},
        {"lighting": "sunset"},
    ],
)
def test_bad_parameters_are_422(client, results, params):
    r = client.get("/api/materials/brass/lod", params=params)
    assert r.status_code == 422, (params, r.text)
    assert "detail" in r.json() or "error" in r.json()


def test_unknown_material_is_404(client, results):
    r = client.get("/api/materials/no-such-material/lod")
    assert r.status_code == 404


def test_benchmarks_lists_and_serves_charts(client, results):
    body = client.get("/api/benchmarks").json()
    assert [c["file"] for c in body["charts"]] == ["speed_accuracy.png"]
    assert body["lod_table"]["materials"] == ["aniso-ggx-strong", "brass"]
    r = client.get(body["charts"][0]["url"])
    assert r.status_code == 200 and r.headers["content-type"] == "image/png"
    assert r.content[:4] == b"\x89PNG"
    assert client.get("/api/benchmarks/files/missing.png").status_code == 404
    assert client.get("/api/benchmarks/files/..%2Fsettings.py").status_code in (404, 422)
    assert client.get("/api/benchmarks/files/x.txt").status_code == 422


def test_cost_model_parameter(client, results, tmp_path):
    """``cost_model``: cold (the default, the answer without the parameter) or warm; each
    orders the candidates by its own measured costs; anything else is a 422."""
    q = {"pixels": 64, "budget": 0.1}
    default = client.get("/api/materials/brass/lod", params=q).json()
    cold = client.get("/api/materials/brass/lod", params={**q, "cost_model": "cold"}).json()
    assert default == cold and cold["cost_model"] == "cold"
    # the fixture's file is version 1 (cold only): warm has no measured GL costs, static order
    warm = client.get("/api/materials/brass/lod", params={**q, "cost_model": "warm"})
    assert warm.status_code == 200 and warm.json()["cost_model"] == "warm"
    assert all(c["gl_ms"] is None for c in warm.json()["candidates"])
    assert warm.json()["candidates"][0]["candidate"] == "blinn-phong"
    # a version-2 file whose warm costs put nbrdf-4x4 first (measurably), cold ones ggx first
    names = list(all_candidates())
    (tmp_path / "lod_table.json").write_text((results / "lod_table.json").read_text())

    def cands(first: str) -> dict:
        out = {}
        for i, n in enumerate(names):
            med = 0.1 if n == first else 1.0 + i
            sh = {"median": med, "ci95": [med * 0.9, med * 1.1]}
            out[n] = {"shading_ms": med, "frame_ms": med + 1, "shading": sh}
        return out

    gl = {
        "version": 2,
        "renderer": "test",
        "basis_size": 256,
        "models": {
            m: {"basis_size": 256, "sizes": {"256": {"candidates": cands(f)}}}
            for m, f in (("cold", "ggx"), ("warm", "nbrdf-4x4"))
        },
    }
    (tmp_path / "lod_gl_timing.json").write_text(json.dumps(gl))
    client.app.state.lod_results_dir = tmp_path
    try:
        for model, first in (("cold", "ggx"), ("warm", "nbrdf-4x4")):
            body = client.get("/api/materials/brass/lod", params={**q, "cost_model": model}).json()
            assert body["choice"]["candidate"] == first, model
            assert body["candidates"][0]["gl_ms"] == 0.1
            assert body["candidates"][0]["gl_ms_ci95"] == pytest.approx([0.09, 0.11])
    finally:
        client.app.state.lod_results_dir = results
    for bad in ("hot", "", "WARM"):
        r = client.get("/api/materials/brass/lod", params={**q, "cost_model": bad})
        assert r.status_code == 422, (bad, r.text)
        assert "cost_model" in r.text
