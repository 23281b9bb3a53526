"""How much one 64-spp render says: the goal's RMSE ratios over 16 independent seeds.

The convergence benchmark (`nbrdf is-convergence`) records one progressive render per method.
Here each of cosine, fitted Phong and predicted Phong renders the 20 test materials 16 times at
64 spp (seeds 0..15) against the same 4096-spp reference: per seed the mean RMSE over materials,
and two summaries, the median over seeds of that mean (the typical render) and
sqrt(mean over seeds of the MSE) per material, averaged over materials (the expected error,
dominated by rare fireflies: a cosine sample that hits a small light through a glossy lobe).

Usage: python benchmarks/is_seed_spread.py SCENE [--seeds 16]
Writes benchmarks/results/is_seed_spread_<scene>.json. About 3 minutes per scene here.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
METHODS = ("cosine", "phong-fitted", "phong-predicted")


def main() -> None:
    from training.autoencoder.data import load_split
    from training.importance import _predictor, load_labels
    from training.importance.convergence import metrics, render_progressive
    from training.importance.convergence_run import make_method, reference_render
    from training.importance.scenes import make_scene
    from training.importance.train_is import bundle_latents
    from training.library import Library

    ap = argparse.ArgumentParser()
    ap.add_argument("scene")
    ap.add_argument("--seeds", type=int, default=16)
    ap.add_argument("--size", type=int, default=32)
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--data-dir", default=None)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    names = load_split()["test"]
    lib = Library(args.data_dir)
    flat = torch.from_numpy(np.stack([lib.load(n).flat() for n in names]))
    labels = load_labels()
    fitted = [labels[n] for n in names]
    predicted = _predictor().predict(bundle_latents(names)[0])
    scene = make_scene(args.scene, args.size)
    ref = reference_render(scene, flat, fitted, 4096, seed=1000).images[-1]
    mse = {}
    for m in METHODS:
        sampler = make_method(m, fitted, predicted)
        runs = [render_progressive(scene, flat, sampler, [64], seed=s) for s in range(args.seeds)]
        mse[m] = np.stack([metrics(r.images[-1], ref)["rmse"].numpy() ** 2 for r in runs])
    per_seed = {m: np.sqrt(v).mean(1) for m, v in mse.items()}  # (S,) mean RMSE over materials
    typical = {m: float(np.median(v)) for m, v in per_seed.items()}
    expected = {m: float(np.sqrt(v.mean(0)).mean()) for m, v in mse.items()}

    def ratios(d: dict) -> dict:
        return {
            "phong_predicted_over_cosine": d["phong-predicted"] / d["cosine"],
            "phong_predicted_over_fitted": d["phong-predicted"] / d["phong-fitted"],
            "phong_fitted_over_cosine": d["phong-fitted"] / d["cosine"],
        }

    p_ratio = per_seed["phong-predicted"] / per_seed["cosine"]
    doc = {
        "command": f"python benchmarks/is_seed_spread.py {args.scene} --seeds {args.seeds}",
        "scene": args.scene,
        "size": args.size,
        "spp": 64,
        "seeds": args.seeds,
        "materials": names,
        "per_seed_mean_rmse": {m: v.tolist() for m, v in per_seed.items()},
        "per_seed_predicted_over_cosine": {
            "min": float(p_ratio.min()),
            "median": float(np.median(p_ratio)),
            "max": float(p_ratio.max()),
        },
        "typical": {"rmse": typical, "ratios": ratios(typical)},
        "expected": {"rmse": expected, "ratios": ratios(expected)},
        "expected_per_material": {
            n: {m: float(np.sqrt(mse[m][:, i].mean())) for m in METHODS}
            for i, n in enumerate(names)
        },
    }
    out = RESULTS / f"is_seed_spread_{args.scene}.json"
    out.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps({"typical": doc["typical"]["ratios"], "expected": doc["expected"]["ratios"]}))
    print(f"per-seed predicted/cosine: {doc['per_seed_predicted_over_cosine']}; wrote {out}")


if __name__ == "__main__":
    main()
