"""Paper Table 2 on our split: AE vs PCA (and the weight-loss AE), MAE / RMSE / SSIM.

Protocol in ``training.autoencoder.metrics``. ``reconstruction_table`` returns JSON-ready
results; ``plot_comparison`` draws the test renders side by side.
"""

from __future__ import annotations

import time
from pathlib import Path

import numpy as np
import torch

from training.autoencoder.data import AEData
from training.autoencoder.metrics import SphereRenderer, image_metrics, summarise
from training.autoencoder.train import decode_numpy, encode_numpy, load_model


def ae_renders(model_path: Path, flat: np.ndarray, renderer: SphereRenderer) -> np.ndarray:
    model, _ = load_model(model_path)
    return renderer.render_numpy(decode_numpy(model, encode_numpy(model, flat)))


def pca_renders(
    data: AEData, test_names: list[str], renderer: SphereRenderer, n_components: int = 32
) -> tuple[np.ndarray, np.ndarray, dict]:
    """(PCA-reconstructed renders, renders of the un-compressed tables (grid floor), info)."""
    from training.pca_baseline import PCABaseline, make_grid, table_fr, tabulate
    from training.render import render_directional

    t0 = time.perf_counter()
    grid = make_grid()
    train = tabulate(data.augmented(data.split["train"]), grid)
    pca = PCABaseline(grid, n_components).fit(train)
    del train
    test = tabulate(data.stack(test_names), grid)
    recon = pca.reconstruct(test)
    with torch.no_grad():
        r_pca = render_directional(table_fr(recon, grid), renderer.geometry).numpy()
        r_tab = render_directional(table_fr(test, grid), renderer.geometry).numpy()
    info = {
        "grid_entries": int(grid.valid.sum()),
        "grid_shape": list(grid.shape),
        "n_components": n_components,
        "explained_variance_ratio_sum": float(np.sum(pca.explained)),
        "seconds": round(time.perf_counter() - t0, 1),
    }
    return r_pca, r_tab, info


def cached_pca_renders(
    data: AEData, names: list[str], renderer: SphereRenderer, cache: Path | None
) -> tuple[np.ndarray, np.ndarray, dict]:
    """``pca_renders``, reusing ``cache`` (.npz) when it holds the same split and materials."""
    import json

    key = json.dumps({"train": data.split["train"], "test": names, "size": renderer.size})
    if cache is not None and Path(cache).is_file():
        blob = np.load(cache, allow_pickle=False)
        if str(blob["key"]) == key:
            return blob["pca"], blob["table"], json.loads(str(blob["info"]))
    r_pca, r_tab, info = pca_renders(data, names, renderer)
    if cache is not None:
        Path(cache).parent.mkdir(parents=True, exist_ok=True)
        np.savez_compressed(cache, key=key, pca=r_pca, table=r_tab, info=json.dumps(info))
    return r_pca, r_tab, info


def reconstruction_table(
    data: AEData,
    models: dict[str, Path],
    with_pca: bool = True,
    names: list[str] | None = None,
    pca_cache: Path | None = None,
) -> tuple[dict, dict[str, np.ndarray], np.ndarray]:
    """Metrics of each AE in ``models`` (label -> autoencoder.pt) and of PCA on ``names``
    (default: the test split). Returns (results, renders by method, reference renders)."""
    names = list(names or data.split["test"])
    renderer = SphereRenderer(64)
    flat = data.stack(names)
    ref = renderer.render_numpy(flat)
    results: dict = {"materials": names, "protocol": "see training.autoencoder.metrics"}
    renders: dict[str, np.ndarray] = {}
    for label, path in models.items():
        renders[label] = ae_renders(path, flat, renderer)
        results[label] = summarise(image_metrics(renders[label], ref), names)
    if with_pca:
        r_pca, r_tab, info = cached_pca_renders(data, names, renderer, pca_cache)
        renders["pca"] = r_pca
        results["pca"] = summarise(image_metrics(r_pca, ref), names)
        results["pca"]["info"] = info
        results["pca_grid_floor"] = summarise(image_metrics(r_tab, ref), names)
    return results, renders, ref


def plot_comparison(
    ref: np.ndarray, renders: dict[str, np.ndarray], names: list[str], path: Path
) -> None:
    """PNG: one column per material, rows = reference and each method (display tonemap)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = [("original NBRDF", ref), *renders.items()]
    fig, axes = plt.subplots(len(rows), len(names), figsize=(1.2 * len(names), 1.3 * len(rows)))
    axes = np.atleast_2d(axes)
    for r, (label, imgs) in enumerate(rows):
        for c, name in enumerate(names):
            ax = axes[r, c]
            ax.imshow(np.clip(np.nan_to_num(imgs[c]), 0, 1) ** (1 / 2.2))
            ax.set_xticks([])
            ax.set_yticks([])
            if r == 0:
                ax.set_title(name, fontsize=5)
            if c == 0:
                ax.set_ylabel(label, fontsize=7)
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=120)
    plt.close(fig)
