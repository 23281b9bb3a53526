"""``nbrdf bench-fit accuracy``: our fits of the RGL measurements against the released fits of
the same materials and the parametric baselines, under the protocol of ``training.evaluate``.

Per material: reference = the RGL ``.bsdf`` (Mitsuba 3); methods = ``ours`` (the default
recipe: Rusinkiewicz sampling), ``ours-hemisphere`` (same recipe, hemisphere sampling),
``released``
(data/nbrdf/rgl/<name>.h5), each baseline of ``training.baselines`` and ``dupuy`` (the
data-driven microfacet fit of Dupuy et al. 2015, ``training.baselines.dupuy``) and ``npf`` (the
non-parametric factor model of Bagher et al. 2016, ``training.baselines.npf``). Results merge into
the JSON (so materials can be run in separate jobs) and a PNG chart is redrawn from it.
"""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from training.fit.config import FitConfig

METHODS_DEFAULT = (
    "ours",
    "ours-hemisphere",
    "released",
    "ggx",
    "blinn-phong",
    "cook-torrance",
    "abc",
    "sgd",
    "dupuy",
    "npf",
)


def run_material(bsdf: Path, data_dir: Path, methods, cfg: FitConfig, proto) -> dict:
    from training.baselines import BASELINES, fit_baseline
    from training.evaluate import evaluate, render_views
    from training.fit.run import dim_rule, sets_for
    from training.fit.sources import open_source
    from training.fit.train import fit_sets

    ref = open_source(str(bsdf))
    ref_views = render_views(ref.brdf, proto)
    out: dict = {"reference": str(bsdf), "sha256": ref.sha256, "methods": {}}
    train = held = None
    for method in methods:
        t0 = time.perf_counter()
        info: dict = {}
        if method in ("ours", "ours-rusinkiewicz", "ours-hemisphere"):
            c = FitConfig(**{**cfg.to_dict(), "hidden": tuple(cfg.hidden)})
            if method != "ours":  # "ours" is the default recipe as it is
                c.sampling = method.removeprefix("ours-")
            tr, he = sets_for(ref.brdf, c, ref.spec)
            c, rule = dim_rule(c, tr)
            res = fit_sets([tr], [he], c, desc=f"{ref.name} {method}")
            model = res.model().to_weights()
            info = {
                "epochs": res.epochs,
                "fit_seconds": round(res.seconds, 2),
                "heldout_loss": res.heldout_loss[0],
                "memory_bytes": 4 * model.n_weights,
                "dim_rule": rule,
            }
        elif method == "released":
            from training.formats import load_weights

            model = load_weights(data_dir / "nbrdf" / "rgl" / f"{ref.name}.h5")
            info = {"memory_bytes": 4 * model.n_weights}
        elif method in BASELINES:
            if train is None:
                train, held = sets_for(ref.brdf, cfg, ref.spec)
            model, rep = fit_baseline(method, train, n=20_000, steps=150, lbfgs_steps=20)
            info = {
                k: rep[k]
                for k in (
                    "loss",
                    "start_losses",
                    "start_spread",
                    "failed_starts",
                    "params",
                    "memory_bytes",
                )
            }
        elif method == "dupuy":
            from training.baselines.dupuy import fit_dupuy

            if train is None:
                train, held = sets_for(ref.brdf, cfg, ref.spec)
            model, rep = fit_dupuy(ref.brdf, train, n=20_000)
            keep = ("loss", "start_losses", "start_spread", "failed_starts", "memory_bytes")
            info = {k: rep[k] for k in keep}
            info["fit"] = {
                k: rep[k]
                for k in (
                    "diffuse_luminance_removed",
                    "eigenvalue_f0_luminance",
                    "power_iterations",
                    "n_params",
                )
            }
            info["fit"]["train_sampling"] = cfg.sampling
            info["params"] = rep["params"]
        elif method == "npf":
            from training.baselines.npf import fit_npf

            if train is None:
                train, held = sets_for(ref.brdf, cfg, ref.spec)
            model, rep = fit_npf(train)
            keep = ("loss", "loss_by_iteration", "start_losses", "start_spread", "failed_starts")
            info = {k: rep[k] for k in (*keep, "memory_bytes", "params")}
        else:
            raise ValueError(f"unknown method {method!r}")
        scores = evaluate(model, ref.brdf, proto, ref_views)
        info.update(
            summary=scores["summary"],
            images=scores["images"],
            by_theta_i=scores["brdf_space"]["by_theta_i"],
            seconds=round(time.perf_counter() - t0, 2),
        )
        out["methods"][method] = info
        s = scores["summary"]
        print(
            f"{ref.name:28s} {method:16s} SSIM {s['ssim']:.4f} (dir {s['ssim_directional']:.4f}"
            f" env {s['ssim_env']:.4f}) MAE {s['mae']:.5f} log-L1 {s['log_l1']:.5f}",
            flush=True,
        )
    return out


def summarize(materials: dict) -> dict:
    """Mean per method, and the goals: beats released on every material in SSIM and MAE;
    mean SSIM deficit (1 - SSIM) at most half the released one; rusinkiewicz > hemisphere."""
    methods = sorted({m for r in materials.values() for m in r["methods"]})
    table = {}
    for m in methods:
        rows = [r["methods"][m]["summary"] for r in materials.values() if m in r["methods"]]
        table[m] = {
            k: float(np.mean([row[k] for row in rows]))
            for k in ("mae", "rmse", "ssim", "ssim_directional", "ssim_env", "log_l1")
        }
        table[m]["n"] = len(rows)
    goals = {}
    both = [r["methods"] for r in materials.values() if {"ours", "released"} <= set(r["methods"])]
    if both:
        goals["beats_released_ssim_every_material"] = all(
            r["ours"]["summary"]["ssim"] > r["released"]["summary"]["ssim"] for r in both
        )
        goals["beats_released_mae_every_material"] = all(
            r["ours"]["summary"]["mae"] < r["released"]["summary"]["mae"] for r in both
        )
        d_ours = np.mean([1 - r["ours"]["summary"]["ssim"] for r in both])
        d_rel = np.mean([1 - r["released"]["summary"]["ssim"] for r in both])
        goals["ssim_deficit_ours"] = float(d_ours)
        goals["ssim_deficit_released"] = float(d_rel)
        goals["deficit_ratio"] = float(d_ours / d_rel)
        goals["halves_released_deficit"] = bool(d_ours <= 0.5 * d_rel)
    pair = [
        r["methods"] for r in materials.values() if {"ours", "ours-hemisphere"} <= set(r["methods"])
    ]
    for key in ("ssim", "ssim_env", "log_l1") if pair else ():
        sign = -1 if key == "log_l1" else 1  # fraction of materials where Rusinkiewicz wins
        wins = [
            sign * r["ours"]["summary"][key] > sign * r["ours-hemisphere"]["summary"][key]
            for r in pair
        ]
        goals[f"rusinkiewicz_beats_hemisphere_{key}"] = float(np.mean(wins))
    return {"table": table, "goals": goals}


def chart(materials: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = sorted(materials)
    methods = [m for m in METHODS_DEFAULT if any(m in materials[n]["methods"] for n in names)]
    fig, axes = plt.subplots(1, 2, figsize=(13, 4.2))
    for ax, key, label in ((axes[0], "ssim", "1 - SSIM (log)"), (axes[1], "mae", "MAE (log)")):
        w = 0.8 / len(methods)
        for j, m in enumerate(methods):
            vals = [
                materials[n]["methods"].get(m, {}).get("summary", {}).get(key, np.nan)
                for n in names
            ]
            vals = [1 - v for v in vals] if key == "ssim" else vals
            ax.bar(np.arange(len(names)) + j * w, vals, w, label=m)
        ax.set_xticks(np.arange(len(names)) + 0.4 - w / 2)
        ax.set_xticklabels([n.removesuffix("_rgb") for n in names], rotation=20, fontsize=8)
        ax.set_yscale("log")
        ax.set_ylabel(label)
    axes[0].legend(fontsize=7, ncol=2)
    fig.suptitle("RGL measured materials: lower is better (mean over 4 directional + env views)")
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run(
    bsdfs: list[Path],
    data_dir: Path,
    out: Path,
    methods,
    cfg: FitConfig,
    proto,
    command: str | None = None,
) -> dict:
    """Fit and score each material, merging into ``out``; ``command`` (the command line) is
    recorded with the recipe of the network rows."""
    import torch

    from training.baselines import BASELINES

    unknown = set(methods) - {*METHODS_DEFAULT, "ours-rusinkiewicz", *BASELINES}
    if unknown:
        raise ValueError(
            f"unknown method(s) {', '.join(sorted(unknown))}; known: {', '.join(METHODS_DEFAULT)}"
        )
    torch.set_num_threads(cfg.threads)
    doc = json.loads(out.read_text()) if out.is_file() else {"materials": {}}
    for b in bsdfs:
        name = b.name.removesuffix(".bsdf")
        fresh = run_material(b, data_dir, methods, cfg, proto)
        if name in doc["materials"]:  # keep methods measured by earlier runs
            fresh["methods"] = {**doc["materials"][name]["methods"], **fresh["methods"]}
        doc["materials"][name] = fresh
        if "recipe" not in doc or {"ours", "ours-hemisphere"} & set(methods):
            doc["recipe"] = cfg.to_dict()  # the recipe of the network rows, not of baselines
            if command:
                doc["command"] = command
        doc["protocol"] = proto.__dict__
        doc.update(summarize(doc["materials"]))
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(doc, indent=1))
        chart(doc["materials"], out.with_suffix(".png"))
    return doc
