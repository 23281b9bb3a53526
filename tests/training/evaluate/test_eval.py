"""Evaluation protocol: a model against itself is perfect, errors grow with real differences,
the CLI prints/JSONs the paper's metrics and writes the PNG plots."""

from __future__ import annotations

import json

import numpy as np
from PIL import Image

from training.analytic import GGX, Lambert
from training.cli import main
from training.evaluate import ProtocolConfig, evaluate

SMALL = ProtocolConfig(size=40, env_samples=16, brdf_samples=20_000)


def test_self_evaluation_is_perfect(blue_acrylic):
    res = evaluate(blue_acrylic, blue_acrylic, SMALL)
    assert set(res["images"]) == {"dir_0", "dir_30", "dir_60", "dir_80", "env"}
    for m in res["images"].values():
        assert m["mae"] == 0 and m["rmse"] == 0 and m["ssim"] == 1.0
    assert res["summary"]["log_l1"] == 0 and res["summary"]["log_l1_hemisphere"] == 0
    bins = res["brdf_space"]["by_theta_i"]
    assert len(bins) == 9 and all(b["log_l1"] == 0 for b in bins) and sum(b["n"] for b in bins)


def test_errors_grow_with_the_difference():
    ref = GGX(alpha=0.15, kd=0.3, ks=0.5)
    near = GGX(alpha=0.17, kd=0.3, ks=0.5)
    far = GGX(alpha=0.5, kd=0.1, ks=0.5)
    a, b = evaluate(near, ref, SMALL)["summary"], evaluate(far, ref, SMALL)["summary"]
    assert 0 < a["mae"] < b["mae"] and 0 < a["log_l1"] < b["log_l1"]
    assert 1 > a["ssim"] > b["ssim"]


def test_grazing_bins_show_grazing_errors():
    # a model that only differs at grazing incidence: error concentrated in the last bins
    class Grazing:
        name, anisotropic = "grazing", False

        def fr(self, wi, wo):
            f = Lambert(albedo=0.5).fr(wi, wo)
            return f * np.where(wi[:, 2:3] < 0.2, 3.0, 1.0)

    res = evaluate(Grazing(), Lambert(albedo=0.5), SMALL)
    bins = res["brdf_space"]["by_theta_i"]
    assert bins[0]["log_l1"] == 0 and bins[-1]["log_l1"] > 0.01


def test_eval_cli_json_text_and_plots(tmp_path, capsys, released_dir):
    model = released_dir / "blue-acrylic.h5"
    assert main(["eval", str(model), "--reference", str(model), "--json", "--size", "32"]) == 0
    out = json.loads(capsys.readouterr().out)
    assert out["summary"]["ssim"] == 1.0 and out["summary"]["mae"] == 0
    plots = tmp_path / "plots"
    ref = "ggx:alpha=0.2,kd=0.2,ks=0.5"
    assert (
        main(["eval", str(model), "--reference", ref, "--size", "32", "--plots", str(plots)]) == 0
    )
    text = capsys.readouterr().out
    assert "SSIM" in text and "dir_80" in text and "env" in text
    for name in ("lobes.png", "renders.png"):
        with Image.open(plots / name) as im:
            assert im.size[0] > 100 and im.size[1] > 30
    assert main(["eval", "missing.h5", "--reference", ref]) == 1
    assert "no such file" in capsys.readouterr().err
