"""2-D maps of the material space (paper Fig. 11): t-SNE and PCA of the latent codes.

Both are deterministic for a given seed and input: t-SNE (scikit-learn, PCA init,
``random_state=seed``, single-threaded) and PCA (SVD, with each axis' sign fixed so the
projection's largest-magnitude coordinate is positive).
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np


def pca_2d(latents: np.ndarray) -> np.ndarray:
    """(K, D) -> (K, 2) projection on the first two principal axes (sign-fixed)."""
    x = np.asarray(latents, dtype=np.float64)
    x = x - x.mean(0)
    _, _, vt = np.linalg.svd(x, full_matrices=False)
    y = x @ vt[:2].T
    for a in range(2):
        if y[np.argmax(np.abs(y[:, a])), a] < 0:
            y[:, a] = -y[:, a]
    return y


def tsne_2d(latents: np.ndarray, seed: int = 0, perplexity: float = 30.0) -> np.ndarray:
    """(K, D) -> (K, 2) t-SNE embedding; perplexity is capped at (K - 1) / 3."""
    from sklearn.manifold import TSNE

    x = np.asarray(latents, dtype=np.float64)
    if len(x) < 4:
        raise ValueError(f"t-SNE needs at least 4 materials, got {len(x)}")
    perp = min(perplexity, (len(x) - 1) / 3)
    tsne = TSNE(2, perplexity=perp, init="pca", random_state=seed, n_jobs=1)
    return tsne.fit_transform(x)


def material_maps(latents: np.ndarray, seed: int = 0) -> dict[str, np.ndarray]:
    """{'tsne': (K, 2), 'pca': (K, 2)} of (K, D) latents."""
    return {"tsne": tsne_2d(latents, seed), "pca": pca_2d(latents)}


SPLIT_STYLE = {
    "train": ("o", "tab:blue"),
    "test": ("^", "tab:red"),
    "extra": ("s", "tab:green"),
}


def plot_maps(
    maps: dict[str, np.ndarray],
    names: list[str],
    splits: list[str],
    colours: np.ndarray | None,
    path: Path,
    label: bool = True,
) -> None:
    """PNG with the t-SNE and PCA maps side by side; marker = split, fill = albedo colour."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(16, 8))
    for ax, key in zip(axes, ("tsne", "pca")):
        xy = maps[key]
        for split, (marker, edge) in SPLIT_STYLE.items():
            sel = [i for i, s in enumerate(splits) if s == split]
            if not sel:
                continue
            face = np.clip(colours[sel], 0, 1) ** (1 / 2.2) if colours is not None else edge
            ax.scatter(
                xy[sel, 0],
                xy[sel, 1],
                c=face,
                marker=marker,
                edgecolors=edge,
                linewidths=1.5,
                s=60,
                label=f"{split} ({len(sel)})",
            )
        if label:
            for i, n in enumerate(names):
                ax.annotate(
                    n, xy[i], fontsize=5, alpha=0.7, xytext=(3, 3), textcoords="offset points"
                )
        ax.set_title(f"{key.upper()} of the 32-D latent codes")
        ax.legend(loc="best")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)


def write_maps_json(maps: dict, names: list[str], splits: list[str], path: Path, seed: int) -> None:
    rows = [
        {"name": n, "split": s, "tsne": maps["tsne"][i].tolist(), "pca": maps["pca"][i].tolist()}
        for i, (n, s) in enumerate(zip(names, splits))
    ]
    path.parent.mkdir(parents=True, exist_ok=True)
    path.write_text(json.dumps({"seed": seed, "materials": rows}, indent=1) + "\n")
