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


def _directions(n: int):
    import torch

    from training.fit.sampling import sample_directions

    return tuple(torch.from_numpy(a).float() for a in sample_directions(n, seed=5))


def interleaved_costs(frs: dict, rounds: int = 9, n: int = 1_000_000) -> dict[str, dict]:
    """Seconds per million evaluations of each ``fr`` of ``frs`` (name -> fr(wi, wo) on torch
    tensors), timed in ``rounds`` interleaved rounds (each round times every model once, in a
    rotated order, after one untimed warm-up call each), so that load that comes and goes
    falls on all models alike: name -> median, min and max over the rounds."""
    import torch

    wi, wo = _directions(n)
    names = list(frs)
    times: dict[str, list[float]] = {k: [] for k in names}
    with torch.no_grad():
        for k in names:
            frs[k](wi[:1000], wo[:1000])
        for r in range(rounds):
            for k in names[r % len(names) :] + names[: r % len(names)]:
                t0 = time.perf_counter()
                frs[k](wi, wo)
                times[k].append((time.perf_counter() - t0) * 1e6 / n)
    return {
        k: {"median": float(np.median(v)), "min": float(min(v)), "max": float(max(v))}
        for k, v in times.items()
    }


def network_fr(hidden: tuple[int, ...]):
    """A torch ``fr`` of one network of ``hidden`` widths with Glorot weights (seed 0): the
    cost of a dense ReLU network does not depend on its weights."""
    from training.fit.train import init_flat
    from training.render import nbrdf_fr

    return nbrdf_fr(init_flat(1, hidden, "glorot", 0), hidden)


def measure_costs(doc: dict, acc_path: Path, rounds: int = 9) -> None:
    """Re-time every network of ``doc["sizes"]`` and every baseline of ``doc["analytic"]``
    together (``interleaved_costs``) and store the median as ``seconds_per_million``, with
    ``seconds_per_million_range`` (min, max) and the conditions in ``doc["costs"]``."""
    import os

    import torch

    frs = {f"nbrdf:{k}": network_fr(tuple(r["hidden"])) for k, r in doc["sizes"].items()}
    frs.update(_baseline_frs(doc, acc_path))
    load0 = os.getloadavg()
    t0 = time.time()
    costs = interleaved_costs(frs, rounds)
    for name, c in costs.items():
        kind, key = name.split(":", 1)
        row = doc["sizes"][key] if kind == "nbrdf" else doc["analytic"][key]
        row["seconds_per_million"] = c["median"]
        row["seconds_per_million_range"] = [c["min"], c["max"]]
    doc["costs"] = {
        "how": f"median of {rounds} interleaved rounds over 10^6 pairs, torch float32 "
        "(Dupuy, NPF: numpy float64), no grad",
        "torch_threads": torch.get_num_threads(),
        "measured_at": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime(t0)),
        "seconds": round(time.time() - t0, 1),
        "load_average_start": [round(x, 2) for x in load0],
        "load_average_end": [round(x, 2) for x in os.getloadavg()],
    }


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
    measure_costs(doc, out.parent / "fit_accuracy.json")
    out.write_text(json.dumps(doc, indent=1))
    chart(doc, out.with_suffix(".png"))
    return doc


def remeasure(out: Path, threads: int = 2, rounds: int = 9) -> dict:
    """``bench-fit sizes --costs-only``: re-time the stored sweep's networks and baselines
    (``measure_costs``) without refitting, and redraw the chart."""
    import torch

    if not out.is_file():
        raise FileNotFoundError(f"{out}: no size sweep to re-time (run bench-fit sizes first)")
    torch.set_num_threads(threads)
    doc = json.loads(out.read_text())
    measure_costs(doc, out.parent / "fit_accuracy.json", rounds)
    out.write_text(json.dumps(doc, indent=1))
    chart(doc, out.with_suffix(".png"))
    return doc


TABULATED = {
    "dupuy": ("training.baselines.dupuy", "DupuyBRDF"),
    "npf": ("training.baselines.npf", "NPFBRDF"),
}


def _analytic_points(doc: dict, acc_path: Path, names: list[str]) -> None:
    """Baselines' mean SSIM on the same materials (from fit_accuracy.json) and memory: the
    parametric ones (black triangles) and the tabulated Dupuy and NPF (green diamonds). Their
    cost is timed by ``measure_costs``, the tabulated ones in numpy with the first material's
    fitted tables (kept here as ``params``)."""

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
        if vals:
            doc["analytic"][m] = {
                "ssim": float(np.mean(vals)),
                "memory_bytes": 4 * model.n_params,
                "n_materials": len(vals),
            }
    for m, (module, cls) in TABULATED.items():
        rows = [acc[n]["methods"][m] for n in names if n in acc and m in acc[n]["methods"]]
        if not rows:
            continue
        model = getattr(importlib.import_module(module), cls)(**rows[0]["params"])
        doc["analytic"][m] = {
            "ssim": float(np.mean([r["summary"]["ssim"] for r in rows])),
            "memory_bytes": 4 * model.n_floats,
            "n_materials": len(rows),
            "evaluated_in": "numpy (float64; the others in torch)",
            "timed_with": next(n for n in names if n in acc and m in acc[n]["methods"]),
        }
    vals = [
        acc[n]["methods"]["released"]["summary"]["ssim"]
        for n in names
        if n in acc and "released" in acc[n]["methods"]
    ]
    if vals:
        doc["released_21x21_ssim"] = float(np.mean(vals))


def _baseline_frs(doc: dict, acc_path: Path) -> dict:
    """ "analytic:NAME" -> torch ``fr`` of each baseline of ``doc["analytic"]`` (parametric
    models at their first start; Dupuy and NPF with the tables fitted to the material named
    ``timed_with``, from ``acc_path``)."""
    from training.baselines import BASELINES

    frs = {}
    acc = json.loads(acc_path.read_text())["materials"] if acc_path.is_file() else {}
    for m, row in doc.get("analytic", {}).items():
        if m in BASELINES:
            model = BASELINES[m]
            raw = model.raw_init(model.starts()[0])
            frs[f"analytic:{m}"] = lambda a, b, model=model, raw=raw: model.fr(a, b, raw)
        elif m in TABULATED and row.get("timed_with") in acc:
            module, cls = TABULATED[m]
            params = acc[row["timed_with"]]["methods"][m]["params"]
            model = getattr(importlib.import_module(module), cls)(**params)
            frs[f"analytic:{m}"] = lambda a, b, model=model: model.fr(a.numpy(), b.numpy())
    return frs


def chart(doc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.3))
    for ax, xkey, xlabel in (
        (axes[0], "memory_bytes", "memory (bytes, float32, log)"),
        (
            axes[1],
            "seconds_per_million",
            "s per 1e6 evaluations (log; bars: fastest to slowest round)",
        ),
    ):
        for layers, style in ((1, "o-"), (2, "s-")):
            rows = [r for r in doc["sizes"].values() if len(r["hidden"]) == layers]
            rows.sort(key=lambda r: r["memory_bytes"])
            (line,) = ax.plot(
                [r[xkey] for r in rows],
                [1 - r["ssim"] for r in rows],
                style,
                label=f"NBRDF, {layers} hidden layer{'s' * (layers - 1)}",
            )
            _range_bars(ax, xkey, rows, line.get_color())
            for r in rows:
                ax.annotate("x".join(map(str, r["hidden"])), (r[xkey], 1 - r["ssim"]), fontsize=6)
        full = doc["sizes"].get("21x21")
        if full and "released_21x21_ssim" in doc:
            loss = 1 - doc["released_21x21_ssim"]
            ax.plot(full[xkey], loss, "r*", label="released 21x21 fit")
            ax.annotate("released", (full[xkey], loss), fontsize=7)
        for m, r in doc.get("analytic", {}).items():
            ax.plot(r[xkey], 1 - r["ssim"], "gD" if "evaluated_in" in r else "k^")
            _range_bars(ax, xkey, [r], "g" if "evaluated_in" in r else "k")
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


def _range_bars(ax, xkey: str, rows: list[dict], color: str) -> None:
    """Horizontal bars from the fastest to the slowest timing round (cost axis only)."""
    rows = [r for r in rows if xkey == "seconds_per_million" and "seconds_per_million_range" in r]
    if not rows:
        return
    x = np.array([r[xkey] for r in rows])
    lo = np.array([r["seconds_per_million_range"][0] for r in rows])
    hi = np.array([r["seconds_per_million_range"][1] for r in rows])
    y = [1 - r["ssim"] for r in rows]
    ax.errorbar(x, y, xerr=[x - lo, hi - x], fmt="none", ecolor=color, alpha=0.5, lw=1)
