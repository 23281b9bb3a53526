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
from training.autoencoder.refine import latent_prior, refine_config_for, refine_latents
from training.autoencoder.train import decode_numpy, encode_numpy, load_model


def ae_latents(model, cfg, flat: np.ndarray, data: AEData | None = None) -> np.ndarray:
    """(K, latent) latents of ``flat`` under a loaded model (``load_model``): the encoder's, or
    with ``data`` (the training set the prior comes from) refined as the shipped bundle's
    (``training.autoencoder.refine``)."""
    z0 = encode_numpy(model, flat)
    if data is None:
        return z0
    prior = latent_prior(model, data, cfg.extra_data, cfg.permutations)
    rc = refine_config_for(cfg, prior)
    return refine_latents(model, flat, z0, prior.mean, prior.cov, rc)


def pca_renders(
    data: AEData,
    test_names: list[str],
    renderer: SphereRenderer,
    n_components: int = 32,
    thetas: tuple[float, ...] = (),
) -> tuple[np.ndarray, np.ndarray, dict]:
    """(PCA-reconstructed renders, renders of the un-compressed tables (grid floor), info);
    info["other_views"][theta] holds the PCA renders with the light at each of ``thetas``."""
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
        other = {
            str(th): render_directional(table_fr(recon, grid), renderer.geometry, th).numpy()
            for th in thetas
        }
    info = {
        "grid_entries": int(grid.valid.sum()),
        "grid_shape": list(grid.shape),
        "n_components": n_components,
        "explained_variance_ratio_sum": float(np.sum(pca.explained)),
        "seconds": round(time.perf_counter() - t0, 1),
    }
    return r_pca, r_tab, info, other


def cached_pca_renders(
    data: AEData,
    names: list[str],
    renderer: SphereRenderer,
    cache: Path | None,
    thetas: tuple[float, ...] = (),
) -> tuple[np.ndarray, np.ndarray, dict, dict[str, np.ndarray]]:
    """``pca_renders``, reusing ``cache`` (.npz) when it holds the same split, materials and
    views."""
    import json

    key = json.dumps(
        {"train": data.split["train"], "test": names, "size": renderer.size, "views": thetas}
    )
    if cache is not None and Path(cache).is_file():
        blob = np.load(cache, allow_pickle=False)
        if str(blob["key"]) == key:
            other = {str(th): blob[f"view_{th}"] for th in thetas}
            return blob["pca"], blob["table"], json.loads(str(blob["info"])), other
    r_pca, r_tab, info, other = pca_renders(data, names, renderer, thetas=thetas)
    if cache is not None:
        Path(cache).parent.mkdir(parents=True, exist_ok=True)
        views = {f"view_{th}": other[str(th)] for th in thetas}
        np.savez_compressed(cache, key=key, pca=r_pca, table=r_tab, info=json.dumps(info), **views)
    return r_pca, r_tab, info, other


OTHER_VIEWS = (20.0, 70.0)
"""light inclinations (deg) at which the AE and PCA are also scored: not the training view"""


def reconstruction_table(
    data: AEData,
    models: dict[str, Path],
    with_pca: bool = True,
    names: list[str] | None = None,
    pca_cache: Path | None = None,
    refined: tuple[str, ...] = (),
    other_views: tuple[float, ...] = (),
) -> tuple[dict, dict[str, np.ndarray], np.ndarray]:
    """Metrics of each AE in ``models`` (label -> autoencoder.pt; encoder latents) and of PCA
    on ``names`` (default: the test split). Labels in ``refined`` are also scored with refined
    latents, as ``<label>_refined``. ``other_views``: also score every method with the light
    at these inclinations (results["other_views"]). Returns (results, renders, references)."""
    names = list(names or data.split["test"])
    renderer = SphereRenderer(64)
    flat = data.stack(names)
    ref = renderer.render_numpy(flat)
    results: dict = {"materials": names, "protocol": "see training.autoencoder.metrics"}
    renders: dict[str, np.ndarray] = {}
    runs: dict[str, np.ndarray] = {}  # label -> decoded flat weights
    for label, path in models.items():
        model, cfg = load_model(path)
        runs[label] = decode_numpy(model, ae_latents(model, cfg, flat))
        if label in refined:
            t0 = time.perf_counter()
            z = ae_latents(model, cfg, flat, data)
            results[f"{label}_refined_seconds"] = round(time.perf_counter() - t0, 2)
            runs[f"{label}_refined"] = decode_numpy(model, z)
    for label, decoded in runs.items():
        renders[label] = renderer.render_numpy(decoded)
        results[label] = summarise(image_metrics(renders[label], ref), names)
    pca_other: dict[str, np.ndarray] = {}
    if with_pca:
        r_pca, r_tab, info, pca_other = cached_pca_renders(
            data, names, renderer, pca_cache, other_views
        )
        renders["pca"] = r_pca
        results["pca"] = summarise(image_metrics(r_pca, ref), names)
        results["pca"]["info"] = info
        results["pca_grid_floor"] = summarise(image_metrics(r_tab, ref), names)
    if other_views:
        results["other_views"] = {}
        for th in other_views:
            view = SphereRenderer(64, th)
            ref_v = view.render_numpy(flat)
            row = {
                label: _brief(image_metrics(view.render_numpy(decoded), ref_v), names)
                for label, decoded in runs.items()
            }
            if str(th) in pca_other:
                row["pca"] = _brief(image_metrics(pca_other[str(th)], ref_v), names)
            results["other_views"][str(th)] = row
    return results, renders, ref


def _brief(metrics, names: list[str]) -> dict:
    return {k: v for k, v in summarise(metrics, names).items() if k != "per_material"}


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
