"""``nbrdf fit`` / ``fit-batch`` command lines: each option, and bad input (clear error, no
output file)."""

from __future__ import annotations

import json

import numpy as np
import pytest

from training.cli import main

TINY = ["--samples", "3000", "--max-epochs", "2", "--quiet"]


def _fit(tmp_path, source, *extra, name="out.nbrdf.json"):
    out = tmp_path / name
    rc = main(["fit", source, "-o", str(out), *TINY, *extra])
    return rc, out


def test_fit_options_reach_the_report(tmp_path):
    rc, out = _fit(
        tmp_path,
        "ggx:alpha=0.2,kd=0.2/0.1/0.05,ks=0.6",
        "--sampling",
        "hemisphere",
        "--hidden",
        "8,8",
        "--seed",
        "5",
        "--device",
        "cpu",
        "--batch-size",
        "256",
        "--lr",
        "0.002",
        "--schedule",
        "cosine",
        "--patience",
        "3",
        "--threads",
        "1",
        "--haze-eps",
        "none",
        "--init",
        "torch",
        "--adam-beta2",
        "0.95",
    )
    assert rc == 0
    from training.formats import load_weights

    assert load_weights(out).hidden == (8, 8)
    rep = json.loads((tmp_path / "out.fit.json").read_text())
    opts = rep["options"]
    assert opts["sampling"] == "hemisphere" and opts["hidden"] == [8, 8] and opts["seed"] == 5
    assert opts["batch_size"] == 256 and opts["lr"] == 0.002 and opts["schedule"] == "cosine"
    assert opts["samples"] == 3000 and opts["max_epochs"] == 2 and opts["threads"] == 1
    assert opts["haze_eps"] is None and rep["heldout_loss"] == rep["heldout_eq1"]
    assert opts["init"] == "torch" and opts["adam_beta2"] == 0.95
    assert rep["n_weights"] == 6 * 8 + 8 + 8 * 8 + 8 + 8 * 3 + 3
    assert rep["source_kind"] == "analytic" and len(rep["source_sha256"]) == 64
    import torch

    assert rep["machine"]["torch"] == torch.__version__  # fits are reproducible per release
    assert rep["machine"]["numpy"] == np.__version__
    assert rep["machine"]["cores"] >= 1 and rep["machine"]["torch_threads"] >= 1
    assert rep["machine"]["cpu"]  # the model name: another CPU can give other fits
    rc, out = _fit(
        tmp_path,
        "lambert:albedo=0.5",
        "--haze-eps",
        "0.01",
        "--haze-weight",
        "0.5",
        name="h.nbrdf.json",
    )
    rep = json.loads((tmp_path / "h.fit.json").read_text())
    assert rc == 0 and rep["options"]["haze_eps"] == 0.01 and rep["options"]["haze_weight"] == 0.5
    assert "0.5 * mean |log(0.01 + f_true" in rep["loss"]
    assert rep["heldout_loss"] > rep["heldout_eq1"]


def test_fit_paper_recipe_and_anisotropic_flag(tmp_path):
    rc, out = _fit(
        tmp_path,
        "aniso-ggx:alpha_x=0.1,alpha_y=0.3",
        "--anisotropic",
        "--recipe",
        "paper",
        "--max-epochs",
        "1",
        name="a.nbrdf.json",
    )
    assert rc == 0 and out.is_file()
    rep = json.loads((tmp_path / "a.fit.json").read_text())
    assert rep["options"]["anisotropic"] is True
    assert rep["options"]["batch_size"] == 512 and rep["options"]["lr"] == 5e-4
    assert rep["options"]["max_epochs"] == 1 and rep["options"]["patience"] is None
    assert rep["options"]["init"] == "glorot" and rep["options"]["adam_beta2"] == 0.999
    from training.formats import load_weights

    assert load_weights(out).anisotropic
    aniso = "aniso-ggx:alpha_x=0.05"
    rc = main(["fit", aniso, "--anisotropic", "-o", str(tmp_path / "b.h5"), *TINY])
    assert rc == 1 and not (tmp_path / "b.h5").exists()


def test_fit_from_released_weights(tmp_path, released_dir):
    src = released_dir / "blue-acrylic.h5"
    rc, out = _fit(tmp_path, str(src))
    assert rc == 0
    assert json.loads((tmp_path / "out.fit.json").read_text())["source_kind"] == "nbrdf"


def test_fit_from_merl_binary(tmp_path):
    from training.analytic import Lambert
    from training.formats import merl

    table = merl.MerlTable.tabulate(Lambert(albedo=(0.6, 0.3, 0.2)).fr, name="lam")
    path = tmp_path / "lam.binary"
    table.write(path)
    rc, out = _fit(tmp_path, str(path), "--max-epochs", "4", "--batch-size", "512")
    assert rc == 0
    rep = json.loads((tmp_path / "out.fit.json").read_text())
    assert rep["source_kind"] == "merl" and rep["heldout_eq1"] < 0.05


@pytest.mark.parametrize(
    "content, message",
    [
        (b"\x5a\x00\x00\x00" * 10, "truncated"),
        (None, "NaN"),
        ("invalid", "no valid"),
    ],
)
def test_bad_merl_files(tmp_path, capsys, content, message):
    from training.formats import merl

    path = tmp_path / "bad.binary"
    if content is None or content == "invalid":
        head = np.array([90, 90, 180], "<i4").tobytes()
        body = np.full(3 * merl.N, np.nan if content is None else -1.0, "<f8")
        path.write_bytes(head + body.tobytes())
    else:
        path.write_bytes(content)
    rc, out = _fit(tmp_path, str(path))
    assert rc == 1 and not out.exists() and not (tmp_path / "out.fit.json").exists()
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    "name, data, message",
    [
        ("x.bsdf", b"not a tensor file", "tensor file"),
        ("x.h5", b"\x00garbage", "x.h5"),
        ("x.nbrdf.json", b"{not json", "x.nbrdf.json"),
    ],
)
def test_bad_files_clear_error_no_output(tmp_path, capsys, name, data, message):
    path = tmp_path / name
    path.write_bytes(data)
    rc, out = _fit(tmp_path, str(path))
    assert rc == 1 and not out.exists()
    assert message in capsys.readouterr().err


@pytest.mark.parametrize(
    "source, extra, message",
    [
        ("missing.binary", [], "no such file"),
        ("ggx:alpha=nan", [], "alpha"),
        ("phong:n=3", [], "unknown BRDF model"),
        ("lambert:albedo=0.5", ["--device", "nonexistent-device"], "--device"),
        ("no-such-material-xyz", ["--data-dir", "/nonexistent"], "unknown material"),
        ("lambert:albedo=0.5", ["--adam-beta2", "1.5"], "adam_beta2"),
    ],
)
def test_bad_sources_and_options(tmp_path, capsys, source, extra, message):
    rc, out = _fit(tmp_path, source, *extra)
    assert rc == 1 and not out.exists()
    assert message in capsys.readouterr().err


def test_few_steps_per_epoch_warns(tmp_path, capsys):
    rc, out = _fit(tmp_path, "lambert:albedo=0.5")  # 3000 pairs at batch 8192: 1 step
    assert rc == 0 and out.is_file()
    assert "1 optimiser step(s) per epoch" in capsys.readouterr().err
    rc, out = _fit(tmp_path, "lambert:albedo=0.5", "--batch-size", "128", name="b.nbrdf.json")
    assert rc == 0 and "optimiser step" not in capsys.readouterr().err


def test_bad_output_suffix_and_bad_hidden(tmp_path, capsys):
    rc = main(["fit", "lambert:albedo=0.5", "-o", str(tmp_path / "x.txt"), *TINY])
    assert rc == 1 and "unknown weights format" in capsys.readouterr().err
    assert not (tmp_path / "x.txt").exists()
    with pytest.raises(SystemExit):
        main(["fit", "lambert:albedo=0.5", "-o", str(tmp_path / "y.nbrdf.json"), "--hidden", "0,a"])
    assert "--hidden" in capsys.readouterr().err


def test_fit_batch_writes_each_material(tmp_path):
    out = tmp_path / "batch"
    rc = main(
        [
            "fit-batch",
            "lambert:albedo=0.3",
            "ggx:alpha=0.2,ks=0.5",
            "lambert:albedo=0.8",
            "-o",
            str(out),
            "--format",
            "nbrdf.bin",
            *TINY,
        ]
    )
    assert rc == 0
    names = sorted(p.name for p in out.iterdir())
    assert names == sorted(
        [
            "lambert.nbrdf.bin",
            "lambert.fit.json",
            "ggx.nbrdf.bin",
            "ggx.fit.json",
            "lambert-2.nbrdf.bin",
            "lambert-2.fit.json",
        ]
    )
    reps = [json.loads((out / n).read_text()) for n in names if n.endswith(".fit.json")]
    assert all(r["batch_size_k"] == 3 for r in reps)


def test_dim_material_rule(tmp_path):
    """By default every material gets revival through 0.8 and haze eps 1e-4, and a material whose
    median f cos theta_i is below --dim-threshold (2e-3) trains at --dim-lr (5e-3) and haze
    weight 2 instead of the peak lr 1e-2 and weight 0.5; an explicit --lr, --dim-threshold none
    and --recipe paper turn it off."""
    dark, bright = "lambert:albedo=0.002", "lambert:albedo=0.5"  # medians 4e-4 and 0.1

    def report(source, *extra):
        rc, _ = _fit(tmp_path, source, *extra, name="r.nbrdf.json")
        assert rc == 0
        return json.loads((tmp_path / "r.fit.json").read_text())

    for source, dim, lr, weight in ((dark, True, 5e-3, 2.0), (bright, False, 1e-2, 0.5)):
        rep = report(source)
        assert rep["dim_rule"]["dim"] is dim and rep["dim_rule"]["threshold"] == 2e-3
        assert (rep["options"]["lr"], rep["options"]["revive_until"]) == (lr, 0.8)
        assert rep["options"]["haze_weight"] == rep["dim_rule"]["haze_weight"] == weight
        assert f"+ {weight:g} * mean |log(0.0001" in rep["loss"]
        assert rep["options"]["haze_eps"] == 1e-4 and "log(0.0001 + f_true" in rep["loss"]
        assert "revived_units" in rep
    assert 3e-4 < report(dark)["dim_rule"]["median_f_cos"] < 5e-4
    rule = ("--dim-threshold", "1e-3", "--dim-lr", "1e-3", "--dim-haze-eps", "3e-4")
    rep = report(dark, *rule)
    assert rep["dim_rule"]["dim"] and rep["options"]["lr"] == rep["dim_rule"]["lr"] == 1e-3
    assert rep["options"]["haze_eps"] == rep["dim_rule"]["haze_eps"] == 3e-4
    rep = report(bright, *rule)
    assert not rep["dim_rule"]["dim"] and rep["options"]["lr"] == 1e-2
    assert rep["options"]["haze_eps"] == 1e-4
    assert report(bright, "--dim-threshold", "0.5")["options"]["lr"] == 5e-3
    for extra in (("--lr", "0.02"), ("--dim-threshold", "none")):
        rep = report(dark, *extra)
        assert not rep["dim_rule"]["dim"] and rep["dim_rule"]["threshold"] is None
        assert rep["options"]["lr"] == (0.02 if "--lr" in extra else 1e-2)
    assert report(dark, "--lr", "0.02", *rule)["options"]["lr"] == 1e-3  # explicit rule wins
    paper = report(dark, "--recipe", "paper")["options"]
    assert (paper["lr"], paper["revive_until"], paper["haze_eps"]) == (5e-4, None, None)
    # revival: --revive sets it for all or turns it off
    assert report(bright, "--revive", "0.5")["options"]["revive_until"] == 0.5
    assert report(dark, "--revive", "none")["options"]["revive_until"] is None
    # haze eps and weight: an explicit --haze-eps / --haze-weight holds for all
    assert report(dark, "--haze-eps", "0.01")["options"]["haze_eps"] == 0.01
    assert report(dark, "--haze-weight", "1")["options"]["haze_weight"] == 1.0
    assert report(dark, "--dim-haze-weight", "none")["options"]["haze_weight"] == 0.5
    assert report(dark, "--dim-haze-weight", "3")["options"]["haze_weight"] == 3.0
    assert report(bright, "--dim-haze-weight", "3")["options"]["haze_weight"] == 0.5
    assert report(dark, "--haze-eps", "none")["options"]["haze_eps"] is None
    # fit-batch: the dim material forms its own stacked fit at its own rate
    sources = [dark, bright, "lambert:albedo=0.3"]
    cases = (
        ((), [(5e-3, 1), (1e-2, 2), (1e-2, 2)]),
        (("--dim-threshold", "none"), [(1e-2, 3)] * 3),
        (rule, [(1e-3, 1), (1e-2, 2), (1e-2, 2)]),
    )
    for i, (extra, want) in enumerate(cases):
        out = tmp_path / f"batch{i}"
        assert main(["fit-batch", *sources, "-o", str(out), *TINY, *extra]) == 0
        reps = [json.loads(p.read_text()) for p in out.glob("*.fit.json")]
        assert sorted((r["options"]["lr"], r["batch_size_k"]) for r in reps) == want


def test_bad_dim_threshold(tmp_path, capsys):
    rc, out = _fit(tmp_path, "lambert:albedo=0.5", "--dim-threshold", "dark")
    assert rc != 0 and not out.exists()
    assert "--dim-threshold wants a number or 'none'" in capsys.readouterr().err
    rc, out = _fit(tmp_path, "lambert:albedo=0.5", "--dim-threshold", "-1")
    assert rc != 0 and "dim_threshold must be in" in capsys.readouterr().err
    rc, out = _fit(tmp_path, "lambert:albedo=0.5", "--revive", "often")
    assert rc != 0 and not out.exists()
    assert "--revive wants a number or 'none'" in capsys.readouterr().err
    rc, out = _fit(tmp_path, "lambert:albedo=0.5", "--revive", "2")
    assert rc != 0 and "revive_until must be in" in capsys.readouterr().err
    rc, out = _fit(tmp_path, "lambert:albedo=0.5", "--dim-haze-eps", "tiny")
    assert rc != 0 and not out.exists()
    assert "--dim-haze-eps wants a number or 'none'" in capsys.readouterr().err
    rc, out = _fit(tmp_path, "lambert:albedo=0.5", "--dim-haze-eps", "5")
    assert rc != 0 and "dim_haze_eps must be in" in capsys.readouterr().err
    rc, out = _fit(tmp_path, "lambert:albedo=0.5", "--dim-haze-weight", "heavy")
    assert rc != 0 and not out.exists()
    assert "--dim-haze-weight wants a number or 'none'" in capsys.readouterr().err
    rc, out = _fit(tmp_path, "lambert:albedo=0.5", "--dim-haze-weight", "-1")
    assert rc != 0 and "dim_haze_weight must be in" in capsys.readouterr().err


def test_fit_batch_bad_source_writes_nothing(tmp_path, capsys):
    out = tmp_path / "batch"
    rc = main(["fit-batch", "lambert:albedo=0.5", "missing.bsdf", "-o", str(out), *TINY])
    assert rc == 1 and not out.exists()
    assert "missing.bsdf" in capsys.readouterr().err


def test_bench_merl_seeds_and_recipe_overrides(tmp_path, capsys, released_dir):
    merl_dir = tmp_path / "data" / "nbrdf" / "merl"
    merl_dir.mkdir(parents=True)
    (merl_dir / "blue-acrylic.h5").symlink_to(released_dir / "blue-acrylic.h5")
    out = tmp_path / "merl.json"
    argv = ["bench-fit", "merl", "--materials", "blue-acrylic", "--size", "16"]
    argv += ["--data-dir", str(tmp_path / "data"), "--out", str(out), "--seeds", "0", "3"]
    for pair in ("samples=3000", "holdout=500", "max_epochs=2", "haze_eps=none", "lr=0.003"):
        argv += ["--set", pair]
    assert main(argv) == 0
    doc = json.loads(out.read_text())
    assert doc["seeds"] == [0, 3]
    assert doc["recipe"]["samples"] == 3000 and doc["recipe"]["haze_eps"] is None
    assert doc["recipe"]["lr"] == 0.003
    row = doc["materials"]["blue-acrylic"]
    assert set(row["ssim_by_seed"]) == {"0", "3"}
    assert row["ssim"] == row["ssim_by_seed"]["0"]
    assert row["ssim_min"] == min(row["ssim_by_seed"].values())
    assert row["ssim_by_seed"]["0"] != row["ssim_by_seed"]["3"]  # two seeds, two fits
    assert doc["summary"]["n"] == 1 and doc["machine"]["torch"]
    assert out.with_suffix(".png").stat().st_size > 1000
    # --resume keeps the finished row (no refit: same numbers) and refuses other settings
    assert main([*argv, "--resume"]) == 0
    assert json.loads(out.read_text())["materials"] == doc["materials"]
    assert "1 done, 0 to go" in capsys.readouterr().out
    assert main([*argv, "--resume", "--set", "lr=0.004"]) != 0
    assert "different recipe" in capsys.readouterr().err
    assert json.loads(out.read_text())["materials"] == doc["materials"]


def test_bench_merl_other_teachers(tmp_path, capsys, released_dir):
    """--teachers nielsen refits released Nielsen networks; a name missing from the set is
    refused before any fit, naming the set; a result is not resumed with other teachers."""
    data = tmp_path / "data"
    for db, name in (("nielsen", "bluebook"), ("merl", "blue-acrylic")):
        (data / "nbrdf" / db).mkdir(parents=True)
        (data / "nbrdf" / db / f"{name}.h5").symlink_to(released_dir / f"{name}.h5")
    out = tmp_path / "proxy.json"
    argv = ["bench-fit", "merl", "--teachers", "nielsen", "--size", "16"]
    argv += ["--data-dir", str(data), "--out", str(out)]
    for pair in ("samples=3000", "holdout=500", "max_epochs=2"):
        argv += ["--set", pair]
    assert main(argv) == 0  # no --materials: every network of the set
    doc = json.loads(out.read_text())
    assert doc["teachers"] == "nielsen" and list(doc["materials"]) == ["bluebook"]
    assert 0 < doc["materials"]["bluebook"]["ssim"] <= 1
    assert main([*argv, "--materials", "all", "--resume"]) == 0  # 'all': the same set, done
    assert "1 done, 0 to go" in capsys.readouterr().out
    assert main([*argv, "--materials", "blue-acrylic", "--resume"]) != 0
    err = capsys.readouterr().err
    assert "no released nielsen network named 'blue-acrylic'" in err
    merl_argv = [a if a != "nielsen" else "merl" for a in argv]
    assert main([*merl_argv, "--materials", "blue-acrylic", "--resume"]) != 0
    assert "different teachers" in capsys.readouterr().err
    assert json.loads(out.read_text()) == doc


@pytest.mark.parametrize(
    "pair, message",
    [
        ("lr", "want FIELD=VALUE"),
        ("learning_rate=1", "want FIELD=VALUE"),
        ("seed=3", "want FIELD=VALUE"),
        ("lr=fast", "'fast' is not a valid lr"),
        ("max_epochs=2.5", "'2.5' is not a valid max_epochs"),
        ("lr=-1", "lr must be in"),
    ],
)
def test_bench_merl_rejects_bad_overrides(tmp_path, capsys, pair, message):
    out = tmp_path / "merl.json"
    argv = ["bench-fit", "merl", "--materials", "blue-acrylic", "--out", str(out)]
    assert main([*argv, "--set", pair]) != 0
    assert message in capsys.readouterr().err
    assert not out.exists()


def test_bench_accuracy_probe_of_another_recipe(tmp_path, capsys, shared_data):
    """bench-fit accuracy --set/--seed fits with the changed recipe and records it and the
    command; without --out it refuses (the default file holds the recommended recipe)."""
    bsdf = shared_data / "rgl-measured" / "paper_white_rgb.bsdf"
    out = tmp_path / "probe.json"
    argv = ["bench-fit", "accuracy", "--materials", str(bsdf), "--methods", "ours"]
    argv += ["--size", "16", "--seed", "3"]
    for pair in ("samples=3000", "holdout=500", "max_epochs=2", "haze_weight=0.5"):
        argv += ["--set", pair]
    assert main(argv) != 0
    assert "give --out" in capsys.readouterr().err
    assert main([*argv, "--out", str(out)]) == 0
    doc = json.loads(out.read_text())
    assert doc["recipe"]["seed"] == 3 and doc["recipe"]["samples"] == 3000
    assert doc["recipe"]["haze_weight"] == 0.5
    assert "--set haze_weight=0.5" in doc["command"] and "--seed 3" in doc["command"]
    row = doc["materials"]["paper_white_rgb"]["methods"]["ours"]
    assert row["epochs"] == 2 and 0 < row["summary"]["ssim"] <= 1
