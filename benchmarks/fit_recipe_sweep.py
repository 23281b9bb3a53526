"""Recipe sweep: held-out loss and image SSIM of several fitting recipes on cached training
sets, many recipes in parallel processes (2 torch threads each).

    python benchmarks/fit_recipe_sweep.py prepare CACHE MATERIAL.bsdf ...   # needs mitsuba
    python benchmarks/fit_recipe_sweep.py run CACHE OUT.json [--jobs 7]

``prepare`` stores the sampled targets (seeded, so directions are regenerated) and reference
renders; ``run`` needs only torch/numpy/scikit-image, so it runs on machines without mitsuba.
"""

from __future__ import annotations

import json
import sys
import time
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np

OLD_BASE = dict(batch_size=1024, lr=2e-3, max_epochs=20, patience=4, init="torch", adam_beta2=0.999)
"""FitConfig's defaults when the first recipes below were swept; every recipe is applied on top of
this (the defaults changed since, docs/benchmarks.md), so each name keeps meaning what it did"""

B8192 = dict(batch_size=8192, patience=None, init="glorot", haze_eps=None)
"""the large-batch recipes of the beta2 sweep (Eq. 1 alone)"""

RECIPES = {
    "paper": dict(
        batch_size=512, lr=5e-4, schedule="constant", max_epochs=100, patience=None, init="glorot"
    ),
    "oc_b2048_3e-3_e20": dict(batch_size=2048, lr=3e-3, max_epochs=20, patience=None),
    "oc_b1024_2e-3_e20": dict(batch_size=1024, lr=2e-3, max_epochs=20, patience=None),
    "oc_b1024_3e-3_e12": dict(batch_size=1024, lr=3e-3, max_epochs=12, patience=None),
    "oc_b2048_5e-3_e12": dict(batch_size=2048, lr=5e-3, max_epochs=12, patience=None),
    "oc_b4096_5e-3_e20": dict(batch_size=4096, lr=5e-3, max_epochs=20, patience=None),
    "oc_b4096_1e-2_e30": dict(batch_size=4096, lr=1e-2, max_epochs=30, patience=None),
    "oc_b8192_1e-2_e40": dict(batch_size=8192, lr=1e-2, max_epochs=40, patience=None),
    "cos_b2048_3e-3_e20": dict(
        batch_size=2048, lr=3e-3, schedule="cosine", max_epochs=20, patience=None
    ),
    "oc_b2048_3e-3_e20_glorot": dict(
        batch_size=2048, lr=3e-3, max_epochs=20, patience=None, init="glorot"
    ),
    "oc_b512_1e-3_e10": dict(batch_size=512, lr=1e-3, max_epochs=10, patience=None),
    "default": dict(),
    "default_mixed": dict(sampling="mixed"),
    "haze0.001": dict(haze_eps=0.001),
    "haze0.01": dict(haze_eps=0.01),
    "haze0.001_w0.5": dict(haze_eps=0.001, haze_weight=0.5),
    "noh": dict(haze_eps=None),
    "haze0.001_w2": dict(haze_eps=0.001, haze_weight=2.0),
    "haze0.001_e30": dict(haze_eps=0.001, max_epochs=30),
    "default_seed1": dict(seed=1),
    "default_seed2": dict(seed=2),
    "smoke": dict(batch_size=65536, lr=1e-2, max_epochs=1, patience=None),
    "hemi_oc_b2048_3e-3_e20": dict(
        batch_size=2048, lr=3e-3, max_epochs=20, patience=None, sampling="hemisphere"
    ),
    # the beta2 sweep that led to today's default (docs/benchmarks.md, Fitting speed)
    "eq1_paper100": dict(
        batch_size=512,
        lr=5e-4,
        schedule="constant",
        max_epochs=100,
        patience=None,
        init="glorot",
        haze_eps=None,
        straight_through=False,
    ),
    "b8192_7e-3_e20_b2_0.999": dict(B8192, lr=7e-3, max_epochs=20, adam_beta2=0.999),
    "b8192_7e-3_e20_b2_0.99": dict(B8192, lr=7e-3, max_epochs=20, adam_beta2=0.99),
    "b8192_7e-3_e60_b2_0.999": dict(B8192, lr=7e-3, max_epochs=60, adam_beta2=0.999),
    "b8192_7e-3_e60_b2_0.99": dict(B8192, lr=7e-3, max_epochs=60, adam_beta2=0.99),
    "b8192_1.2e-2_e60_b2_0.99": dict(B8192, lr=1.2e-2, max_epochs=60, adam_beta2=0.99),
    "b8192_2e-2_e60_b2_0.99": dict(B8192, lr=2e-2, max_epochs=60, adam_beta2=0.99),
    "b8192_2e-2_e60_b2_0.999": dict(B8192, lr=2e-2, max_epochs=60, adam_beta2=0.999),
}


def prepare(cache: Path, paths: list[str]) -> None:
    from training.evaluate.protocol import ProtocolConfig, render_views
    from training.fit.config import FitConfig
    from training.fit.dataset import evaluate_source
    from training.fit.sampling import sample_directions
    from training.fit.sources import open_source

    cache.mkdir(parents=True, exist_ok=True)
    cfg, proto = FitConfig(), ProtocolConfig(size=96)
    for p in paths:
        src = open_source(p)
        arrays = {}
        for sampling in ("rusinkiewicz", "hemisphere"):
            wi, wo = sample_directions(cfg.samples, sampling, cfg.seed)
            arrays[f"f_{sampling}"] = evaluate_source(src.brdf, wi, wo)[0].astype(np.float32)
        wi, wo = sample_directions(cfg.holdout, "rusinkiewicz", cfg.seed + 1_000_003)
        arrays["f_holdout"] = evaluate_source(src.brdf, wi, wo)[0].astype(np.float32)
        for view, img in render_views(src.brdf, proto).items():
            arrays[f"view_{view}"] = img.astype(np.float32)
        np.savez(cache / f"{src.name}.npz", **arrays)
        print("prepared", src.name, flush=True)


def _set(f: np.ndarray, sampling: str, n: int, seed: int, keep: int | None = None):
    import torch

    from training.conventions import directions_to_network_input
    from training.fit.dataset import TrainingSet
    from training.fit.sampling import sample_directions

    wi, wo = sample_directions(n, sampling, seed)
    wi, wo, f = wi[:keep], wo[:keep], f[:keep].astype(np.float64)
    ok = np.isfinite(f).all(-1)
    wi, wo, f = wi[ok], wo[ok], f[ok]
    as32 = lambda a: torch.from_numpy(np.ascontiguousarray(a, dtype=np.float32))  # noqa: E731
    x = directions_to_network_input(wi, wo)
    return TrainingSet(as32(x), as32(wi[:, 2:3]), as32(np.log1p(f * wi[:, 2:3])), wi, wo)


def one(job: tuple[str, str, str]) -> dict:
    import torch

    from training.evaluate.protocol import ProtocolConfig, image_metrics, render_views
    from training.fit.config import FitConfig
    from training.fit.train import fit_sets

    torch.set_num_threads(2)
    npz, recipe, device = job
    data = np.load(npz)
    opts = {**OLD_BASE, **RECIPES[recipe]}
    cfg = FitConfig(progress=False, device=device, **opts)
    data_seed = 0  # the cache was sampled with FitConfig().seed
    if cfg.sampling == "mixed":  # regenerate from the two cached halves
        from training.fit.dataset import TrainingSet

        half = cfg.samples // 2
        a = _set(data["f_rusinkiewicz"], "rusinkiewicz", cfg.samples, data_seed, half)
        b = _set(data["f_hemisphere"], "hemisphere", cfg.samples, data_seed, half)
        train = TrainingSet(
            *(torch.cat([getattr(a, k), getattr(b, k)]) for k in ("x", "cos_i", "target")),
            np.concatenate([a.wi, b.wi]),
            np.concatenate([a.wo, b.wo]),
        )
    else:
        train = _set(data[f"f_{cfg.sampling}"], cfg.sampling, cfg.samples, data_seed)
    held = _set(data["f_holdout"], "rusinkiewicz", cfg.holdout, data_seed + 1_000_003)
    res = fit_sets([train], [held], cfg)
    model = res.model().to_weights()
    proto = ProtocolConfig(size=96)
    views = render_views(model, proto)
    metrics = {v: image_metrics(views[v], data[f"view_{v}"]) for v in views}
    return {
        "material": Path(npz).stem,
        "recipe": recipe,
        "seconds": res.seconds,
        "heldout": res.heldout_loss[0],
        "best_epoch": res.best_epoch[0],
        "curve": [(h["seconds"], h["heldout"][0]) for h in res.history],
        "ssim": float(np.mean([m["ssim"] for m in metrics.values()])),
        "mae": float(np.mean([m["mae"] for m in metrics.values()])),
        "views": metrics,
    }


def run(cache: Path, out: Path, jobs: int, recipes: list[str], device: str) -> None:
    work = [
        (str(p), r, device)
        for p in sorted(cache.glob("*.npz"))
        for r in recipes
        if f"f_{RECIPES[r].get('sampling', 'rusinkiewicz')}".replace("mixed", "hemisphere")
        in np.load(p).files
    ]
    work.sort(key=lambda j: j[1] != "paper")  # the slow ones first
    results = []
    t0 = time.time()
    with ProcessPoolExecutor(jobs) as pool:
        for r in pool.map(one, work):
            results.append(r)
            print(
                f"{time.time() - t0:6.0f}s {r['material']:28s} {r['recipe']:26s} "
                f"{r['seconds']:6.1f}s heldout {r['heldout']:.5f} ssim {r['ssim']:.4f} "
                f"mae {r['mae']:.5f}",
                flush=True,
            )
            out.write_text(json.dumps(results, indent=1))


if __name__ == "__main__":
    if sys.argv[1] == "prepare":
        prepare(Path(sys.argv[2]), sys.argv[3:])
    else:
        jobs = int(sys.argv[sys.argv.index("--jobs") + 1]) if "--jobs" in sys.argv else 7
        rec = (
            sys.argv[sys.argv.index("--recipes") + 1].split(",")
            if "--recipes" in sys.argv
            else list(RECIPES)
        )
        dev = sys.argv[sys.argv.index("--device") + 1] if "--device" in sys.argv else "cpu"
        run(Path(sys.argv[2]), Path(sys.argv[3]), jobs, rec, dev)
