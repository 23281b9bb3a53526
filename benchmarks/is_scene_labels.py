"""Scene-fitted Blinn-Phong sampling labels for one convergence scene, and a predictor trained on
them: does the veach goal (predicted Phong <= 0.5 x cosine RMSE at 64 spp) need labels fitted
under the scene's own lighting?

For every material of the autoencoder split (80 train + 20 test), the Phong mixture (exponent n,
weight w) is picked from a grid by the scene's own 64-spp RMSE against a 4096-spp reference
(mean of ``--label-seeds`` renders; seeds distinct from the evaluation seeds). A predictor
(``training.importance.predictor.train``, MSE on the targets, the default config) is trained on
the 80 training materials' scene labels and their bundle latents. The 20 test materials are then
rendered with evaluation seeds: cosine, the standard labels (fitted under uniform white light)
and their predictor (the shipped one), the scene labels and the scene predictor.

Usage: python benchmarks/is_scene_labels.py [--scene veach] [--size 32]
Writes benchmarks/results/is_scene_labels_<scene>.json and .png. About 6 minutes here.
"""

from __future__ import annotations

import argparse
import json
import time
from pathlib import Path

import numpy as np
import torch

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
EXPONENTS = (10, 30, 100, 300, 1000, 3000, 10000, 20000)
WEIGHTS = (0.1, 0.3, 0.5, 0.7, 0.9, 0.99)


def main() -> None:
    from tqdm import tqdm

    from training.autoencoder.data import load_split
    from training.importance import _predictor, load_labels
    from training.importance.convergence import metrics, render_progressive
    from training.importance.convergence_run import make_method, reference_render
    from training.importance.predictor import Predictor, PredictorConfig, train
    from training.importance.samplers import Cosine, PhongMix
    from training.importance.scenes import make_scene
    from training.importance.train_is import bundle_latents
    from training.library import Library

    ap = argparse.ArgumentParser()
    ap.add_argument("--scene", default="veach")
    ap.add_argument("--size", type=int, default=32)
    ap.add_argument("--spp", type=int, default=64)
    ap.add_argument("--ref-spp", type=int, default=4096)
    ap.add_argument("--label-seeds", type=int, nargs="+", default=[101, 102, 103])
    ap.add_argument("--eval-seeds", type=int, nargs="+", default=[0, 1, 2, 3, 4])
    ap.add_argument("--data-dir", default=None)
    ap.add_argument("--threads", type=int, default=1)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    t_start = time.perf_counter()

    split = load_split()
    names = list(split["train"]) + list(split["test"])
    lib = Library(args.data_dir)
    flat = torch.from_numpy(np.stack([lib.load(n).flat() for n in names]))
    labels = load_labels()
    fitted = [labels[n] for n in names]
    scene = make_scene(args.scene, args.size)
    k = len(names)
    ref = reference_render(scene, flat, fitted, args.ref_spp, seed=1000).images[-1]

    def rmse(sampler, seeds) -> np.ndarray:
        """(K,) mean over seeds of the per-material RMSE at args.spp."""
        runs = [
            metrics(render_progressive(scene, flat, sampler, [args.spp], seed=s).images[-1], ref)
            for s in seeds
        ]
        return np.mean([r["rmse"].numpy() for r in runs], 0)

    grid = [(n, w) for n in EXPONENTS for w in WEIGHTS]
    scores = np.stack(
        [
            rmse(PhongMix(_full(k, n), _full(k, w)), args.label_seeds)
            for n, w in tqdm(grid, desc="scene label grid")
        ]
    )  # (G, K)
    best = scores.argmin(0)
    scene_labels = {
        name: {"phong": {"exponent": float(grid[b][0]), "weight": float(grid[b][1])}}
        for name, b in zip(names, best)
    }

    z, _ = bundle_latents(names)
    train_names, test_names = list(split["train"]), list(split["test"])
    idx_train = [names.index(n) for n in train_names]
    idx_test = [names.index(n) for n in test_names]
    targets = np.array(
        [
            [
                np.log10(scene_labels[n]["phong"]["exponent"]),
                scene_labels[n]["phong"]["weight"],
                np.log10(labels[n]["ggx"]["alpha"]),  # GGX columns unused here
                labels[n]["ggx"]["weight"],
            ]
            for n in names
        ]
    )
    pred_scene = Predictor(train(z[idx_train], targets[idx_train], PredictorConfig()))
    p_scene = pred_scene.predict(z)
    p_standard = _predictor().predict(z)

    methods = {
        "cosine": Cosine(),
        "phong-fitted (uniform-light labels)": make_method("phong-fitted", fitted, None),
        "phong-predicted (shipped predictor)": make_method("phong-predicted", fitted, p_standard),
        "phong-scene-fitted": make_method("phong-fitted", list(scene_labels.values()), None),
        "phong-scene-predicted": make_method("phong-predicted", fitted, p_scene),
    }
    per = {m: rmse(s, args.eval_seeds) for m, s in tqdm(methods.items(), desc="evaluation")}
    test = {m: float(v[idx_test].mean()) for m, v in per.items()}
    cos = test["cosine"]
    doc = {
        "command": f"python benchmarks/is_scene_labels.py --scene {args.scene} --size {args.size}",
        "scene": args.scene,
        "size": args.size,
        "spp": args.spp,
        "ref_spp": args.ref_spp,
        "label_seeds": args.label_seeds,
        "eval_seeds": args.eval_seeds,
        "grid": {"exponents": EXPONENTS, "weights": WEIGHTS},
        "test_rmse_mean": test,
        "test_ratio_to_cosine": {m: v / cos for m, v in test.items()},
        "scene_predicted_over_scene_fitted": test["phong-scene-predicted"]
        / test["phong-scene-fitted"],
        "per_material_test": {
            n: {m: float(per[m][i]) for m in methods} for n, i in zip(test_names, idx_test)
        },
        "scene_labels": scene_labels,
        "scene_predicted_test": {n: p_scene[i]["phong"] for n, i in zip(test_names, idx_test)},
        "seconds": round(time.perf_counter() - t_start, 1),
    }
    out = RESULTS / f"is_scene_labels_{args.scene}.json"
    out.write_text(json.dumps(doc, indent=1) + "\n")
    _plot(doc, RESULTS / f"is_scene_labels_{args.scene}.png")
    for m, v in test.items():
        print(f"{m:40s} RMSE {v:.4f}  / cosine {v / cos:.3f}")
    print(f"wrote {out}")


def _full(k: int, value: float) -> torch.Tensor:
    return torch.full((k, 1, 1), float(value))


def _plot(doc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(doc["per_material_test"])
    methods = list(doc["test_rmse_mean"])
    fig, ax = plt.subplots(figsize=(11, 4.5))
    width = 0.8 / len(methods)
    for j, m in enumerate(methods):
        cos = np.array([doc["per_material_test"][n]["cosine"] for n in names])
        v = np.array([doc["per_material_test"][n][m] for n in names]) / cos
        ax.bar(np.arange(len(names)) + j * width, v, width, label=m)
    ax.axhline(0.5, color="k", lw=0.8, ls="--")
    ax.set_xticks(np.arange(len(names)) + 0.4)
    ax.set_xticklabels(names, rotation=70, fontsize=7)
    ax.set_ylabel(f"RMSE / cosine at {doc['spp']} spp")
    ax.set_title(f"{doc['scene']}: scene-fitted vs uniform-light Phong labels (test materials)")
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
