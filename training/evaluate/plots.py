"""Figures of an evaluation: polar lobe plots (paper Fig. 8) and render comparisons (PNG, with
the linear renders beside them as float32 OpenEXR)."""

from __future__ import annotations

import math
import os
from pathlib import Path
from typing import Any

import numpy as np

from training.brdf import BRDF

POLAR_THETAS_DEG = (0.0, 30.0, 60.0, 80.0)
LUMA = np.array([0.2126, 0.7152, 0.0722])


def _agg():
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def lobe(brdf: BRDF, theta_i_deg: float, n: int = 721) -> tuple[np.ndarray, np.ndarray]:
    """In the plane of incidence (wi at azimuth 0): theta_o (n,) radians in (-pi/2, pi/2)
    (negative = the mirror side) and luminance f_r cos(theta_i) (n,)."""
    ti = math.radians(theta_i_deg)
    to = np.linspace(-math.pi / 2 + 1e-3, math.pi / 2 - 1e-3, n)
    wi = np.tile([math.sin(ti), 0.0, max(math.cos(ti), 1e-4)], (n, 1))
    wi /= np.linalg.norm(wi, axis=1, keepdims=True)
    wo = np.stack([np.sin(to), np.zeros(n), np.cos(to)], -1)
    f = np.asarray(brdf.fr(wi, wo), dtype=np.float64)
    return to, (f @ LUMA) * wi[:, 2]


def polar_plot(
    curves: dict[str, Any],
    path: str | os.PathLike,
    title: str = "",
    thetas: tuple[float, ...] = POLAR_THETAS_DEG,
) -> Path:
    """One polar panel per theta_i: radius log10(1e-4 + f_r cos theta_i) luminance, shifted
    so 1e-4 sits at the centre; ``curves`` = label -> BRDF (the first drawn as the reference)."""
    plt = _agg()
    fig, axes = plt.subplots(
        1, len(thetas), subplot_kw={"projection": "polar"}, figsize=(3.2 * len(thetas), 3.4)
    )
    for ax, t in zip(np.atleast_1d(axes), thetas):
        for j, (label, brdf) in enumerate(curves.items()):
            to, y = lobe(brdf, t)
            r = np.log10(1e-4 + np.maximum(y, 0)) + 4
            ax.plot(to, r, "k-" if j == 0 else "--", lw=1.6 if j == 0 else 1.2, label=label)
        ax.set_theta_zero_location("N")
        ax.set_thetamin(-90)
        ax.set_thetamax(90)
        ax.set_title(f"theta_i = {t:g} deg", fontsize=9)
        ax.tick_params(labelsize=7)
    np.atleast_1d(axes)[0].legend(loc="lower left", fontsize=7, bbox_to_anchor=(0, -0.25))
    fig.suptitle(title + "  (radius: log10(1e-4 + f_r cos theta_i) + 4)", fontsize=9)
    fig.tight_layout()
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
    return path


def linear_grid(views: dict[str, dict[str, np.ndarray]]) -> np.ndarray:
    """Rows = label (e.g. reference, model), columns = views: the linear (H, W, 3) renders
    side by side, as rendered (the EXR stores them as float32)."""
    rows = [np.concatenate([imgs[v] for v in imgs], 1) for imgs in views.values()]
    return np.concatenate(rows, 0)


def render_strip(views: dict[str, dict[str, np.ndarray]], path: str | os.PathLike) -> Path:
    """Rows = label (e.g. reference, model), columns = views; display-mapped renders at
    ``path`` (PNG) and the linear ones (``linear_grid``, float32 RGB OpenEXR) beside it, at
    ``path`` with the suffix ``.exr``."""
    from PIL import Image

    from training.evaluate.protocol import display
    from training.formats import exr

    linear = linear_grid(views)
    grid = (display(linear) * 255 + 0.5).astype(np.uint8)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    Image.fromarray(grid).save(path)
    exr.write(linear, path.with_suffix(".exr"))
    return path
