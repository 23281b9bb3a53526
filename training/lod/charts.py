"""Speed against accuracy charts from the saved LOD results (``nbrdf bench``).

``speed_accuracy.png``: per candidate, the median over materials (bars: inter-quartile range)
of 1 - SSIM and MAE at one on-screen size against moderngl shading ms per 256 x 256 frame
(cold: uniform-block programs; warm: baked programs), torch CPU microseconds per evaluation
and memory; materials scored against the teacher and
against measured ground truth drawn separately. ``speed_accuracy_materials.png``: one panel per
material of the sample scene and per anisotropic analytic material (anisotropic networks drawn
hollow), 1 - SSIM against shading cost at every measured size (a panel per material stays
legible for the ~27 of those, not for the 159 of the library). ``speed_accuracy_library.png``:
every library material of the table, per candidate and size, the distribution (box: quartiles,
whiskers: 5th-95th percentile, dots: RGL-data materials) of 1 - SSIM. ``speed_accuracy.json``:
the numbers of the aggregated chart.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from training.lod.selector import candidate_costs, cost_order, losses_at

FLOOR = 1e-5
"""losses below this are drawn at it (the full network scored against itself is exactly 0)"""
AGG_PIXELS = 256


def _plt():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def _x_axes(costs: dict, warm: dict | None = None) -> list[tuple[str, str, dict]]:
    axes = []
    if any(c["gl_ms"] is not None for c in costs.values()):
        axes.append(("gl_ms", "moderngl shading ms / 256x256 frame, cold (uniform block)", {}))
    if warm and any(c["gl_ms"] is not None for c in warm.values()):
        # a shading time at or below 0 (analytic models against the empty material, within
        # noise) cannot sit on a log axis: drawn at 1 microsecond
        ms = {n: max(c["gl_ms"], 1e-3) for n, c in warm.items() if c["gl_ms"] is not None}
        axes.append(("gl_ms_warm", "moderngl shading ms / 256x256 frame, warm (baked)", ms))
    if any(c["torch_evals_per_s"] is not None for c in costs.values()):
        us = {n: 1e6 / c["torch_evals_per_s"] for n, c in costs.items() if c["torch_evals_per_s"]}
        axes.append(("torch_us", "torch CPU microseconds per evaluation", us))
    axes.append(("memory_bytes", "memory (bytes, float32)", {}))
    return axes


def _xval(costs: dict, key: str, extra: dict, name: str):
    return extra.get(name) if key in ("torch_us", "gl_ms_warm") else costs[name][key]


def aggregate(table: dict, costs: dict, pixels: int = AGG_PIXELS) -> dict:
    """reference kind -> candidate -> {ssim_loss / mae: median, q25, q75; n}."""
    out: dict[str, dict] = {}
    for kind in ("teacher", "rgl-measured"):
        mats = [m for m in table["materials"].values() if m["reference"] == kind]
        if not mats:
            continue
        out[kind] = {}
        for n in cost_order(costs):
            vals = [
                losses_at(m["candidates"][n]["scores"], pixels, "all")[:2]
                for m in mats
                if n in m["candidates"]
            ]
            if not vals:
                continue
            a = np.asarray(vals)
            row = {"n": len(vals)}
            for j, k in enumerate(("ssim_loss", "mae")):
                q = np.percentile(a[:, j], [25, 50, 75])
                row[k] = {"median": float(q[1]), "q25": float(q[0]), "q75": float(q[2])}
            out[kind][n] = row
    return out


def speed_accuracy(
    table: dict, costs: dict, path: Path, pixels: int = AGG_PIXELS, warm: dict | None = None
) -> dict:
    """``costs``: the cold model's (``candidate_costs``); ``warm``: the warm model's, drawn on
    its own axis."""
    plt = _plt()
    agg = aggregate(table, costs, pixels)
    axes_def = _x_axes(costs, warm)
    fig, axes = plt.subplots(2, len(axes_def), figsize=(4.6 * len(axes_def), 7.5), squeeze=False)
    colors = {"teacher": "tab:blue", "rgl-measured": "tab:red"}
    labels = {"teacher": "vs the 675-weight teacher", "rgl-measured": "vs measured RGL data"}
    for col, (key, xlabel, extra) in enumerate(axes_def):
        for row, metric in enumerate(("ssim_loss", "mae")):
            ax = axes[row][col]
            for kind, rows in agg.items():
                nets = [n for n in rows if n.startswith("nbrdf")]
                nets.sort(key=lambda n: costs[n]["memory_bytes"])
                for group, style in ((nets, "o-"), ([n for n in rows if n not in nets], "^")):
                    xs = [_xval(costs, key, extra, n) for n in group]
                    keep = [i for i, x in enumerate(xs) if x is not None]
                    if not keep:
                        continue
                    xs = [xs[i] for i in keep]
                    names = [group[i] for i in keep]
                    med = [max(rows[n][metric]["median"], FLOOR) for n in names]
                    lo = [med[i] - max(rows[n][metric]["q25"], FLOOR) for i, n in enumerate(names)]
                    hi = [max(rows[n][metric]["q75"], FLOOR) - med[i] for i, n in enumerate(names)]
                    ax.errorbar(
                        xs,
                        med,
                        yerr=[lo, hi],
                        fmt=style,
                        color=colors[kind],
                        ms=5,
                        capsize=2,
                        label=labels[kind] if style == "o-" else None,
                    )
                    for x, y, n in zip(xs, med, names):
                        ax.annotate(
                            n.replace("nbrdf-", ""),
                            (x, y),
                            fontsize=6,
                            xytext=(3, 3),
                            textcoords="offset points",
                        )
            ax.set_xscale("log")
            ax.set_yscale("log")
            ax.set_xlabel(xlabel, fontsize=8)
            ax.set_ylabel(
                ("1 - SSIM" if metric == "ssim_loss" else "MAE") + f" at {pixels} px", fontsize=8
            )
            ax.tick_params(labelsize=7)
            ax.grid(True, which="both", alpha=0.2)
    axes[0][0].legend(fontsize=7)
    n = {k: len([m for m in table["materials"].values() if m["reference"] == k]) for k in agg}
    who = ", ".join(
        f"{v} {'vs teacher' if k == 'teacher' else 'vs RGL data'}" for k, v in n.items()
    )
    fig.suptitle(
        f"Speed against accuracy: median over materials ({who}; bars: quartiles); "
        "triangles: analytic fits",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return agg


def per_material(table: dict, costs: dict, path: Path, names=None) -> None:
    """One panel per material of ``names`` (default: all of the table)."""
    plt = _plt()
    keep = set(table["materials"] if names is None else names)
    mats = sorted(
        ((n, m) for n, m in table["materials"].items() if n in keep),
        key=lambda kv: (kv[1]["reference"], kv[0]),
    )
    cols = 5
    rows = -(-len(mats) // cols)
    fig, axes = plt.subplots(rows, cols, figsize=(3.1 * cols, 2.6 * rows), squeeze=False)
    key = "gl_ms" if any(c["gl_ms"] is not None for c in costs.values()) else "memory_bytes"
    order = [n for n in cost_order(costs) if costs[n][key] is not None]
    for ax, (name, m) in zip(axes.flat, mats):
        sizes = sorted({int(s) for c in m["candidates"].values() for s in c["scores"]})
        for px in sizes:
            pts = [
                (
                    costs[n][key],
                    max(losses_at(m["candidates"][n]["scores"], px, "all")[0], FLOOR),
                    n,
                )
                for n in order
                if n in m["candidates"]
            ]
            iso = [p for p in pts if not p[2].endswith("-aniso")]
            ani = [p for p in pts if p[2].endswith("-aniso")]
            (line,) = ax.plot([p[0] for p in iso], [p[1] for p in iso], ".", label=f"{px} px", ms=5)
            if ani:
                ax.plot(
                    [p[0] for p in ani],
                    [p[1] for p in ani],
                    "o",
                    mfc="none",
                    color=line.get_color(),
                    ms=5,
                )
        ax.set_xscale("log")
        ax.set_yscale("log")
        ref = {"teacher": "teacher", "analytic": "analytic truth; o: hd6-aniso"}
        ax.set_title(f"{name} ({ref.get(m['reference'], 'RGL data')})", fontsize=7)
        ax.tick_params(labelsize=6)
        ax.grid(True, which="both", alpha=0.2)
    for ax in list(axes.flat)[len(mats) :]:
        ax.axis("off")
    axes[0][0].legend(fontsize=6)
    xl = "moderngl shading ms / 256x256 frame (cold)" if key == "gl_ms" else "memory bytes"
    fig.suptitle(
        f"1 - SSIM (y, worse of directional/environment) against {xl} (x), per "
        "material; each size a colour",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def library(table: dict, costs: dict, path: Path) -> dict:
    """Per size a panel: per isotropic candidate, the spread of 1 - SSIM over every library
    material of the table (teacher-scored: box and whiskers; RGL-scored: red dots)."""
    plt = _plt()
    mats = {n: m for n, m in table["materials"].items() if m["reference"] != "analytic"}
    order = [n for n in cost_order(costs) if not n.endswith("-aniso")]
    order = [n for n in order if any(n in m["candidates"] for m in mats.values())]
    sizes = sorted(
        {int(s) for m in mats.values() for c in m["candidates"].values() for s in c["scores"]}
    )
    fig, axes = plt.subplots(1, len(sizes), figsize=(3.6 * len(sizes), 4.2), squeeze=False)
    stats: dict[str, dict] = {}
    for ax, px in zip(axes[0], sizes):
        teach, rgl = [], []
        for n in order:
            v = {
                k: max(losses_at(m["candidates"][n]["scores"], px, "all")[0], FLOOR)
                for k, m in mats.items()
                if n in m["candidates"]
            }
            teach.append([x for k, x in v.items() if mats[k]["reference"] == "teacher"])
            rgl.append([x for k, x in v.items() if mats[k]["reference"] != "teacher"])
            t = np.asarray(teach[-1]) if teach[-1] else np.asarray([np.nan])
            q = np.nanpercentile(t, [5, 25, 50, 75, 95])
            stats.setdefault(str(px), {})[n] = {
                "n_teacher": len(teach[-1]),
                "p5_q25_median_q75_p95": [float(x) for x in q],
                "rgl": rgl[-1],
            }
        pos = list(range(1, len(order) + 1))
        ax.boxplot([t or [np.nan] for t in teach], positions=pos, whis=(5, 95), showfliers=False)
        for i, r in zip(pos, rgl):
            ax.plot([i] * len(r), r, ".", color="tab:red", ms=3)
        ax.set_yscale("log")
        ax.set_xticks(pos, [n.replace("nbrdf-", "") for n in order], rotation=60, fontsize=7)
        ax.set_title(f"{px} px", fontsize=9)
        ax.tick_params(labelsize=7)
        ax.grid(True, which="both", axis="y", alpha=0.2)
    axes[0][0].set_ylabel("1 - SSIM (worse of directional / environment)", fontsize=8)
    n_t = sum(m["reference"] == "teacher" for m in mats.values())
    fig.suptitle(
        f"Every library material: {n_t} vs their teacher (boxes: quartiles, whiskers 5-95 %), "
        f"{len(mats) - n_t} vs measured RGL data (red dots); candidates in cost order",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)
    return stats


def write_all(
    table: dict, costs_doc: dict | None, gl_doc: dict | None, res: Path, data_dir=None
) -> list[Path]:
    from training.formats.errors import atomic_write_text
    from training.lod.savings import sample_names

    costs = candidate_costs(costs_doc, gl_doc)
    warm = candidate_costs(costs_doc, gl_doc, "warm")
    res.mkdir(parents=True, exist_ok=True)
    p1, p2, p3, pj = (
        res / "speed_accuracy.png",
        res / "speed_accuracy_materials.png",
        res / "speed_accuracy_library.png",
        res / "speed_accuracy.json",
    )
    agg = speed_accuracy(table, costs, p1, warm=warm)
    analytic = [n for n, m in table["materials"].items() if m["reference"] == "analytic"]
    per_material(table, costs, p2, sample_names(table, data_dir) + analytic)
    lib = library(table, costs, p3)
    doc = {
        "pixels": AGG_PIXELS,
        "lighting": "all (worse of directional and environment)",
        "costs": costs,
        "costs_warm": warm,
        "aggregate": agg,
        "library": lib,
        "gl_renderer": (gl_doc or {}).get("renderer"),
        "command": "nbrdf bench",
    }
    atomic_write_text(pj, json.dumps(doc, indent=1) + "\n")
    return [p1, p2, p3, pj]
