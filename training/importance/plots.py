"""Figures of the sampling benchmark (matplotlib, Agg): convergence curves and image grids."""

from __future__ import annotations

from pathlib import Path

import numpy as np

LABELS = {
    "uniform": "uniform",
    "cosine": "cosine",
    "phong-fitted": "Phong (fitted)",
    "phong-predicted": "Phong (predicted)",
    "ggx-fitted": "GGX (fitted)",
    "ggx-predicted": "GGX (predicted)",
}
METRICS = (("mae", "MAE"), ("rmse", "RMSE"), ("mape", "MAPE"), ("psnr", "PSNR (dB)"))


def plot_convergence(res: dict, path: Path) -> None:
    """2 x 4 panels: each metric vs spp (top) and vs seconds per material (bottom)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(2, 4, figsize=(16, 7.5))
    for col, (key, title) in enumerate(METRICS):
        for method, c in res["methods"].items():
            y = c[key]["mean"]
            for row, x in enumerate((c["spp"], c["seconds_per_material"])):
                ax = axes[row, col]
                ax.plot(x, y, marker="o", ms=3, label=LABELS.get(method, method))
                ax.set_xscale("log")
                if key != "psnr":
                    ax.set_yscale("log")
        axes[0, col].set_title(title)
        axes[0, col].set_xlabel("samples per pixel")
        axes[1, col].set_xlabel("render time per material (s)")
    axes[0, 0].legend(fontsize=8)
    n = len(res["materials"])
    fig.suptitle(
        f"{res['scene']}: mean over {n} materials vs reference at {res['ref_spp']} spp "
        "(BRDF values from the NBRDF)"
    )
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)


def plot_grid(res: dict, path: Path, rows: int = 6) -> None:
    """Fig. 13-like grid: materials (rows) x reference + methods at 64 spp, RMSE under each."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    scene = res["_scene"]
    names = res["materials"]
    ref = res["_reference"]
    methods = list(res["_images"])
    spread = np.linspace(0, len(names) - 1, min(rows, len(names))).round().astype(int)
    fig, axes = plt.subplots(
        len(spread),
        len(methods) + 1,
        figsize=(1.9 * (len(methods) + 1), 1.9 * len(spread) + 0.4),
        squeeze=False,
    )
    spp = 64 if 64 in next(iter(res["methods"].values()))["spp"] else "max"
    for r, k in enumerate(spread):
        cols = [("reference", ref[k])] + [(m, res["_images"][m][k]) for m in methods]
        for c, (label, img) in enumerate(cols):
            ax = axes[r, c]
            im = scene.scatter(img).clamp(0, 1) ** (1 / 2.2)
            ax.imshow(im.numpy(), interpolation="nearest")
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(
                    LABELS.get(label, label) + ("" if c == 0 else f"\n{spp} spp"), fontsize=8
                )
            if c == 0:
                ax.set_ylabel(names[k], fontsize=7)
            else:
                rmse = float(((img - ref[k]) ** 2).mean().sqrt())
                ax.set_xlabel(f"RMSE {rmse:.4f}", fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=90)
    plt.close(fig)
