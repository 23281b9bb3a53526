"""Savings of LOD selection on a scene: for a few (pixels, budget) settings, every material of
the scene gets the selector's choice; totals of shading cost (moderngl ms per 256 x 256 frame,
summed over materials, so the ratio is the one for equal-sized objects) and of memory, against
always using the 675-weight network. Under both GL cost models
(``training.lod.selector.COST_MODELS``): ``cold`` (uniform-block programs, the default and the
top level of ``lod_savings.json``) and ``warm`` (baked programs); each model orders the
candidates by its own measured costs, so the choices can differ too
(``cost_models.<model>.scenes``; every row also has ``gl_ratio_by_model`` and
``counts_by_model``).

Two scenes: 'sample' (the sample scene of ``training.lod.scene``: 5 RGL measurements + the 20
autoencoder test-split materials; ``training/default_lod/lod_savings.json`` top level and
``lod_savings.png``) and 'library' (every library material in the table, i.e. all 159 when the
table is complete; ``scenes.library`` and ``lod_savings_library.png``). The analytic
anisotropic entries (``training.lod.aniso``) are in neither: they are not library materials."""

from __future__ import annotations

import json
from collections import Counter
from pathlib import Path

from training.lod.candidates import FULL
from training.lod.selector import (
    COST_MODELS,
    DEFAULT_COST_MODEL,
    Lighting,
    candidate_costs,
    choose,
)

SETTINGS = ((32, 0.02), (64, 0.01), (64, 0.005), (128, 0.005), (256, 0.002), (256, 0.0005))
"""(pixels, budget = largest SSIM loss) pairs of the report"""


def library_names(table: dict) -> list[str]:
    """Table materials that are library materials (not the analytic anisotropic entries)."""
    return sorted(n for n, e in table["materials"].items() if e.get("reference") != "analytic")


def report(
    table: dict, costs: dict, settings=SETTINGS, lighting: Lighting = "all", names=None
) -> dict:
    """Savings over ``names`` (default: every library material of the table)."""
    names = sorted(names) if names is not None else library_names(table)
    full = costs[FULL]
    rows = []
    for px, budget in settings:
        picks = {n: choose(n, table["materials"][n], px, budget, lighting, costs) for n in names}
        chosen = [p["choice"]["candidate"] for p in picks.values()]
        gl = [costs[c]["gl_ms"] for c in chosen]
        row = {
            "pixels": px,
            "budget": budget,
            "lighting": lighting,
            "counts": dict(Counter(chosen)),
            "memory_bytes": sum(costs[c]["memory_bytes"] for c in chosen),
            "memory_bytes_full": full["memory_bytes"] * len(names),
            "choices": {n: c for n, c in zip(names, chosen)},
        }
        row["memory_ratio"] = row["memory_bytes"] / row["memory_bytes_full"]
        if all(v is not None for v in gl) and full["gl_ms"]:
            row["gl_ms"] = sum(gl)
            row["gl_ms_full"] = full["gl_ms"] * len(names)
            row["gl_ratio"] = row["gl_ms"] / row["gl_ms_full"]
        rows.append(row)
    return {"materials": len(names), "settings": rows}


def chart(doc: dict, path: Path, title: str | None = None) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = doc["settings"]
    labels = [f"{r['pixels']} px\n<= {r['budget']:g}" for r in rows]
    fig, axes = plt.subplots(1, 2, figsize=(12, 4))
    x = range(len(rows))
    by_model = [r.get("gl_ratio_by_model") or {"cold": r.get("gl_ratio")} for r in rows]
    for j, m in enumerate(COST_MODELS):
        what = "uniform-block programs" if m == "cold" else "baked programs"
        axes[0].bar(
            [i - 0.27 + 0.27 * j for i in x],
            [float("nan") if b.get(m) is None else b[m] for b in by_model],
            0.27,
            label=f"GL shading time, {m} ({what})",
        )
    axes[0].bar([i + 0.27 for i in x], [r["memory_ratio"] for r in rows], 0.27, label="memory")
    axes[0].axhline(1.0, color="k", lw=0.8)
    axes[0].set_ylim(0, 1.35)  # room for the legend above the bars
    axes[0].set_xticks(list(x), labels, fontsize=7)
    axes[0].set_ylabel("scene total / always 675 weights")
    axes[0].legend(fontsize=7, loc="upper left", ncol=2)
    axes[0].set_title(title or f"Scene of {doc['materials']} materials", fontsize=9)
    from training.lod.candidates import every_candidate

    known = list(every_candidate())
    names = sorted({c for r in rows for c in r["counts"]}, key=lambda n: known.index(n))
    bottom = [0] * len(rows)
    cmap = plt.get_cmap("tab20")
    for n in names:
        v = [r["counts"].get(n, 0) for r in rows]
        color = cmap(known.index(n) % 20)  # one colour per candidate in every chart
        axes[1].bar(list(x), v, bottom=bottom, label=n, color=color)
        bottom = [a + b for a, b in zip(bottom, v)]
    axes[1].set_xticks(list(x), labels, fontsize=7)
    axes[1].set_ylabel("materials")
    axes[1].legend(fontsize=6, loc="upper left", bbox_to_anchor=(1.0, 1.0))
    axes[1].set_title(
        f"Chosen model per setting (budget: largest 1 - SSIM; {DEFAULT_COST_MODEL} cost order)",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def sample_names(table: dict, data_dir=None) -> list[str]:
    """The sample scene's materials that are in the table."""
    from training.lod.scene import sample_scene

    return sorted(m.name for m in sample_scene(data_dir) if m.name in table["materials"])


def write(
    table: dict, costs_doc: dict | None, gl_doc: dict | None, res: Path, data_dir=None
) -> list[Path]:
    from training.formats.errors import atomic_write_text

    names = sample_names(table, data_dir)
    models = {}
    for m in COST_MODELS:
        costs = candidate_costs(costs_doc, gl_doc, m)
        models[m] = {
            "scenes": {"sample": report(table, costs, names=names), "library": report(table, costs)}
        }
    for m in COST_MODELS:  # each row: the shading ratio and choices under every model
        for scene, rep in models[m]["scenes"].items():
            for i, row in enumerate(rep["settings"]):
                others = {k: models[k]["scenes"][scene]["settings"][i] for k in COST_MODELS}
                row["gl_ratio_by_model"] = {k: o.get("gl_ratio") for k, o in others.items()}
                row["counts_by_model"] = {k: o["counts"] for k, o in others.items()}
    default = models[DEFAULT_COST_MODEL]["scenes"]
    sample, library = default["sample"], default["library"]
    doc = {
        **sample,
        "scene": "sample",
        "cost_model": DEFAULT_COST_MODEL,
        "scenes": {"sample": sample, "library": library},
        "cost_models": models,
        "gl_source": {
            "renderer": (gl_doc or {}).get("renderer"),
            "date": (gl_doc or {}).get("date"),
            "basis_size": (gl_doc or {}).get("basis_size", (gl_doc or {}).get("size")),
        },
        "command": "nbrdf bench",
    }
    pj = res / "lod_savings.json"
    pp, pl = res / "lod_savings.png", res / "lod_savings_library.png"
    atomic_write_text(pj, json.dumps(doc, indent=1) + "\n")
    chart(sample, pp, f"Sample scene: {sample['materials']} materials")
    chart(library, pl, f"Library: {library['materials']} materials")
    return [pj, pp, pl]
