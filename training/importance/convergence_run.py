"""``nbrdf is-convergence``: the sampling benchmark (paper Fig. 13, 14, 16).

For each scene: the reference at ``--ref-spp`` (one-sample MIS of cosine, fitted Blinn-Phong,
fitted GGX and, in the veach scene, cones towards each light; balance heuristic), then every
method progressively to ``--max-spp``; errors per material against the reference, averaged
over the materials (the 20 AE test materials by default). Writes ``is_convergence_<scene>.json``,
``is_convergence_<scene>.png`` (metrics vs spp and vs time) and ``is_grid_<scene>.png``
(images at 64 spp with RMSE).
"""

from __future__ import annotations

import json
import time

import numpy as np
import torch
from tqdm import tqdm

from training.importance.convergence import (
    Progressive,
    curves,
    interpolate_at_time,
    render_progressive,
)
from training.importance.samplers import Combined, Cosine, GGXMix, PhongMix, UniformHemisphere
from training.importance.scenes import make_scene

METHODS = ("uniform", "cosine", "phong-fitted", "phong-predicted", "ggx-predicted")


def _param_tensors(params: list[dict], model: str) -> tuple[torch.Tensor, torch.Tensor]:
    key = "exponent" if model == "phong" else "alpha"
    shape = torch.tensor([p[model][key] for p in params], dtype=torch.float32).view(-1, 1, 1)
    weight = torch.tensor([p[model]["weight"] for p in params], dtype=torch.float32)
    return shape, weight.view(-1, 1, 1)


def make_method(method: str, fitted: list[dict], predicted: list[dict] | None):
    if method == "uniform":
        return UniformHemisphere()
    if method == "cosine":
        return Cosine()
    model, source = method.split("-")
    params = fitted if source == "fitted" else predicted
    if params is None:
        raise ValueError(f"method {method} needs the predictor; run `nbrdf train-is`")
    s, w = _param_tensors(params, model)
    return PhongMix(s, w) if model == "phong" else GGXMix(s, w)


def levels_up_to(max_spp: int) -> list[int]:
    if max_spp < 1:
        raise ValueError(f"--max-spp must be >= 1, got {max_spp}")
    out, n = [], 1
    while n <= max_spp:
        out.append(n)
        n *= 2
    return out


def reference_render(
    scene, flat: torch.Tensor, fitted: list[dict], spp: int, seed: int = 1000, progress=None
) -> Progressive:
    """The reference render (``.images[-1]``: (K, P, 3)): ``spp`` samples per pixel of the
    one-sample MIS mixture of cosine, the fitted Phong and GGX lobes and the scene's light
    samplers (unbiased, low variance on every material)."""
    sampler = Combined(
        [
            Cosine(),
            make_method("phong-fitted", fitted, None),
            make_method("ggx-fitted", fitted, None),
            *scene.light_samplers,
        ]
    )
    return render_progressive(scene, flat, sampler, [spp], seed=seed, progress=progress)


def run_scene(
    scene_name: str,
    names: list[str],
    flat: torch.Tensor,
    fitted,
    predicted,
    args,
    methods: tuple[str, ...],
) -> dict:
    scene = make_scene(scene_name, args.size)
    levels = levels_up_to(args.max_spp)
    total = args.ref_spp + len(methods) * levels[-1]
    bar = tqdm(total=total, desc=f"{scene_name}: spp rendered", unit="spp")
    ref = reference_render(
        scene, flat, fitted, args.ref_spp, seed=args.seed + 1000, progress=bar.update
    )
    reference = ref.images[-1]
    results, images = {}, {}
    for j, method in enumerate(methods):
        run = render_progressive(
            scene,
            flat,
            make_method(method, fitted, predicted),
            levels,
            seed=args.seed + j,
            progress=bar.update,
        )
        results[method] = curves(run, reference)
        images[method] = run.images[levels.index(64)] if 64 in levels else run.images[-1]
    bar.close()
    summary = summarise(results, levels)
    return {
        "scene": scene_name,
        "size": [scene.height, scene.width],
        "pixels": int(scene.mask.sum()),
        "ref_spp": args.ref_spp,
        "ref_seconds_per_material": ref.seconds[-1] / len(names),
        "materials": names,
        "methods": results,
        "summary": summary,
        "_reference": reference,
        "_images": images,
        "_scene": scene,
    }


def summarise(results: dict, levels: list[int]) -> dict:
    """RMSE at 64 spp and at the time cosine needs for 64 spp; the goal's ratios."""
    out: dict = {}
    if 64 not in levels:
        return out
    i = levels.index(64)
    out["rmse_at_64spp"] = {m: r["rmse"]["mean"][i] for m, r in results.items()}
    if "cosine" in results:
        t = results["cosine"]["seconds_per_material"][i]
        out["equal_time_seconds_per_material"] = t
        out["rmse_at_equal_time"] = {
            m: interpolate_at_time(r, "rmse", t) for m, r in results.items()
        }
        r64 = out["rmse_at_64spp"]
        if "phong-predicted" in r64:
            out["phong_predicted_over_cosine_64spp"] = r64["phong-predicted"] / r64["cosine"]
            if "phong-fitted" in r64:
                out["phong_predicted_over_fitted_64spp"] = (
                    r64["phong-predicted"] / r64["phong-fitted"]
                )
            rt = out["rmse_at_equal_time"]
            out["phong_predicted_over_cosine_equal_time"] = rt["phong-predicted"] / rt["cosine"]
        per = {m: np.asarray(r["rmse"]["per_material"])[:, i] for m, r in results.items()}
        for m in ("phong-fitted", "phong-predicted", "ggx-predicted"):
            if m in per:
                out[f"materials_where_{m}_loses_to_cosine"] = int((per[m] > per["cosine"]).sum())
    return out


def convergence_command(args) -> int:
    from training.autoencoder.data import load_split
    from training.formats.errors import atomic_write_text
    from training.importance import load_labels
    from training.importance.plots import plot_convergence, plot_grid
    from training.library import Library

    torch.set_num_threads(2)
    names = args.materials or load_split()["test"]
    lib = Library(args.data_dir)
    labels = load_labels()
    missing = [n for n in names if n not in labels]
    if missing:
        raise KeyError(f"no fitted labels for {missing[:3]}; run `nbrdf is-labels`")
    flat = torch.from_numpy(np.stack([lib.load(n).flat() for n in names]))
    fitted = [labels[n] for n in names]
    methods = tuple(args.methods) if getattr(args, "methods", None) else METHODS
    predicted = None
    if any(m.endswith("predicted") for m in methods):
        from training.importance import _predictor
        from training.importance.train_is import bundle_latents

        z, _ = bundle_latents(names)
        t0 = time.perf_counter()
        predicted = _predictor().predict(z)
        predict_seconds = time.perf_counter() - t0
    scenes = ("sphere-env", "veach") if args.scene == "all" else (args.scene,)
    args.out_dir.mkdir(parents=True, exist_ok=True)
    for scene_name in scenes:
        res = run_scene(scene_name, names, flat, fitted, predicted, args, methods)
        plot_convergence(res, args.out_dir / f"is_convergence_{scene_name}.png")
        plot_grid(res, args.out_dir / f"is_grid_{scene_name}.png")
        doc = {k: v for k, v in res.items() if not k.startswith("_")}
        doc["command"] = (
            f"nbrdf is-convergence --scene {scene_name} --size {args.size} "
            f"--max-spp {args.max_spp} --ref-spp {args.ref_spp} --seed {args.seed}"
        )
        doc["parameters"] = {"fitted": fitted, "predicted": predicted}
        if predicted is not None:
            doc["predict_seconds_all_materials"] = predict_seconds
        doc["torch_threads"] = torch.get_num_threads()
        path = args.out_dir / f"is_convergence_{scene_name}.json"
        atomic_write_text(path, json.dumps(doc, indent=1) + "\n")
        print(f"wrote {path}: " + json.dumps(doc["summary"].get("rmse_at_64spp", {})))
    return 0
