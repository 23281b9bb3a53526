"""``nbrdf bench-fit sizes``: network size sweep (paper Fig. 17). Hidden widths 4..32 with one
and two hidden layers, fitted with the recommended recipe to RGL measurements, scored by mean
SSIM; plotted against memory (float32 bytes) and against evaluation cost (measured seconds per
million f_r evaluations in torch, and multiply-adds), with the parametric baselines of
``fit_accuracy.json`` on the same axes when that file exists. The recipe is the recommended one
plus ``straight_through`` (without it most small networks start with a dead output channel)."""

from __future__ import annotations

import importlib
import json
import time
from pathlib import Path

import numpy as np

WIDTHS = (4, 8, 12, 16, 21, 32)


def eval_cost(fr, n: int = 1_000_000, repeats: int = 3) -> float:
    """Seconds per million evaluations of ``fr(wi, wo)`` (torch tensors), best of repeats."""
    import torch

    from training.fit.sampling import sample_directions

    wi, wo = (torch.from_numpy(a).float() for a in sample_directions(n, seed=5))
    best = float("inf")
    with torch.no_grad():
        for _ in range(repeats):
            t0 = time.perf_counter()
            fr(wi, wo)
            best = min(best, time.perf_counter() - t0)
    return best * 1e6 / n


def run(
    bsdfs: list[Path],
    data_dir: Path,
    out: Path,
    proto,
    layers: tuple[int, ...] = (1, 2),
    widths: tuple[int, ...] = WIDTHS,
    threads: int = 2,
    command: str = "",
) -> dict:
    """Fit every size of ``layers`` x ``widths`` to all ``bsdfs`` at once (one batched
    ``fit_sets`` per size, the same training and held-out sets for every size), score, merge
    into ``out`` (so a sweep can be split into runs) and redraw the chart."""
    import torch
    from tqdm.auto import tqdm

    from training.evaluate import evaluate, render_views
    from training.fit.config import FitConfig
    from training.fit.run import machine, sets_for
    from training.fit.sources import open_source
    from training.fit.train import fit_sets
    from training.model import n_weights
    from training.render import nbrdf_fr

    torch.set_num_threads(threads)
    doc = json.loads(out.read_text()) if out.is_file() else {"sizes": {}}
    refs = [open_source(str(b)) for b in bsdfs]
    base = FitConfig(progress=False, straight_through=True, threads=threads)
    doc["recipe"] = {k: v for k, v in base.to_dict().items() if k not in ("hidden", "extra")}
    sets = [sets_for(r.brdf, base, r.spec) for r in tqdm(refs, desc="training sets")]
    views = [render_views(r.brdf, proto) for r in refs]
    sizes = [(w,) * n for n in layers for w in widths]
    for hidden in tqdm(sizes, desc="sizes", unit="size"):
        key = "x".join(map(str, hidden))
        cfg = FitConfig(**{**base.to_dict(), "hidden": hidden, "progress": True})
        res = fit_sets([s[0] for s in sets], [s[1] for s in sets], cfg, desc=f"fit {key}")
        ssim, mae = [], []
        for j, (ref, v) in enumerate(zip(refs, views)):
            s = evaluate(res.model(j).to_weights(), ref.brdf, proto, v)["summary"]
            ssim.append(s["ssim"])
            mae.append(s["mae"])
        widths_all = (6, *hidden, 3)
        doc["sizes"][key] = {
            "hidden": list(hidden),
            "n_weights": n_weights(hidden),
            "memory_bytes": 4 * n_weights(hidden),
            "mult_adds": int(sum(a * b for a, b in zip(widths_all[:-1], widths_all[1:]))),
            "seconds_per_million": eval_cost(nbrdf_fr(res.flat[:1], hidden)),
            "ssim": float(np.mean(ssim)),
            "mae": float(np.mean(mae)),
            "per_material_ssim": ssim,
            "heldout_eq1": res.heldout_eq1,
            "epochs": res.epochs,
            "fit_seconds": round(res.seconds, 1),
            "command": command,
            "machine": machine(),
        }
        tqdm.write(f"{key} {4 * n_weights(hidden)} B  mean SSIM {np.mean(ssim):.4f}")
        doc["materials"] = [r.name for r in refs]
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(doc, indent=1))
    _analytic_points(doc, out.parent / "fit_accuracy.json", [r.name for r in refs])
    out.write_text(json.dumps(doc, indent=1))
    chart(doc, out.with_suffix(".png"))
    return doc


def _analytic_points(doc: dict, acc_path: Path, names: list[str]) -> None:
    """Baselines' mean SSIM on the same materials (from fit_accuracy.json) and their cost: the
    parametric ones (black triangles) and the tabulated Dupuy and NPF (green diamonds, timed in
    numpy with the first material's fitted tables)."""

    from training.baselines import BASELINES

    if not acc_path.is_file():
        return
    acc = json.loads(acc_path.read_text())["materials"]
    doc["analytic"] = {}
    for m, model in BASELINES.items():
        vals = [
            acc[n]["methods"][m]["summary"]["ssim"]
            for n in names
            if n in acc and m in acc[n]["methods"]
        ]
        if not vals:
            continue
        raw = model.raw_init(model.starts()[0])
        cost = eval_cost(lambda a, b, model=model, raw=raw: model.fr(a, b, raw))
        doc["analytic"][m] = {
            "ssim": float(np.mean(vals)),
            "memory_bytes": 4 * model.n_params,
            "seconds_per_million": cost,
            "n_materials": len(vals),
        }
    tabulated = {
        "dupuy": ("training.baselines.dupuy", "DupuyBRDF"),
        "npf": ("training.baselines.npf", "NPFBRDF"),
    }
    for m, (module, cls) in tabulated.items():
        rows = [acc[n]["methods"][m] for n in names if n in acc and m in acc[n]["methods"]]
        if not rows:
            continue
        model = getattr(importlib.import_module(module), cls)(**rows[0]["params"])
        cost = eval_cost(lambda a, b, model=model: model.fr(a.numpy(), b.numpy()))
        doc["analytic"][m] = {
            "ssim": float(np.mean([r["summary"]["ssim"] for r in rows])),
            "memory_bytes": 4 * model.n_floats,
            "seconds_per_million": cost,
            "n_materials": len(rows),
            "evaluated_in": "numpy (float64; the others in torch)",
        }
    for m in ("released",):
        vals = [
            acc[n]["methods"][m]["summary"]["ssim"]
            for n in names
            if n in acc and m in acc[n]["methods"]
        ]
        if vals:
            doc["released_21x21_ssim"] = float(np.mean(vals))


def chart(doc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.3))
    for ax, xkey, xlabel in (
        (axes[0], "memory_bytes", "memory (bytes, float32, log)"),
        (axes[1], "seconds_per_million", "s per 1e6 evaluations (log)"),
    ):
        for layers, style in ((1, "o-"), (2, "s-")):
            rows = [r for r in doc["sizes"].values() if len(r["hidden"]) == layers]
            rows.sort(key=lambda r: r["memory_bytes"])
            ax.plot(
                [r[xkey] for r in rows],
                [1 - r["ssim"] for r in rows],
                style,
                label=f"NBRDF, {layers} hidden layer{'s' * (layers - 1)}",
            )
            for r in rows:
                ax.annotate("x".join(map(str, r["hidden"])), (r[xkey], 1 - r["ssim"]), fontsize=6)
        full = doc["sizes"].get("21x21")
        if full and "released_21x21_ssim" in doc:
            loss = 1 - doc["released_21x21_ssim"]
            ax.plot(full[xkey], loss, "r*", label="released 21x21 fit")
            ax.annotate("released", (full[xkey], loss), fontsize=7)
        for m, r in doc.get("analytic", {}).items():
            ax.plot(r[xkey], 1 - r["ssim"], "gD" if "evaluated_in" in r else "k^")
            ax.annotate(m, (r[xkey], 1 - r["ssim"]), fontsize=7)
        ax.set_xscale("log")
        ax.set_yscale("log")
        ax.set_xlabel(xlabel)
        ax.set_ylabel("1 - mean SSIM (log)")
    axes[0].legend(fontsize=7)
    fig.suptitle(f"Size sweep on {', '.join(doc.get('materials', []))}", fontsize=8)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
