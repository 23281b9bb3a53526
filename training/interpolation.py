"""Latent vs direct weight interpolation between two materials (paper Fig. 12).

Latent path: z(t) = (1 - t) E(a) + t E(b), decoded (endpoints are the AE reconstructions).
Direct path: w(t) = (1 - t) w_a + t w_b on the 675 weights (endpoints are the originals).
Each step is rendered on the 64 x 64 evaluation sphere (``training.autoencoder.metrics``) and
display-tonemapped. Smoothness of a path: the RMSE image change between consecutive steps,
d_i = RMSE(img_{i+1}, img_i); reported are its largest value, its spread (std / mean, the
coefficient of variation; 0 = evenly spaced changes) and max / mean (1 = perfectly even).
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch

DEFAULT_PAIRS = (
    ("blue-acrylic", "gold-metallic-paint"),
    ("white-fabric", "chrome-steel"),
    ("red-fabric", "silver-metallic-paint"),
    ("yellow-matte-plastic", "specular-black-phenolic"),
    ("pink-fabric", "two-layer-gold"),
)


def lerp(a: np.ndarray, b: np.ndarray, steps: int) -> np.ndarray:
    """(D,), (D,) -> (steps, D) evenly from a (t=0) to b (t=1)."""
    t = np.linspace(0.0, 1.0, steps)[:, None]
    return ((1 - t) * a[None] + t * b[None]).astype(np.float32)


def display_images(flat: np.ndarray, size: int = 64) -> np.ndarray:
    """(K, 675) -> (K, size, size, 3) display-tonemapped renders (45 deg light)."""
    from training.autoencoder.metrics import SphereRenderer
    from training.render import to_display

    lin = SphereRenderer(size).render_numpy(flat)
    return to_display(torch.from_numpy(np.nan_to_num(lin))).numpy()


def smoothness(images: np.ndarray) -> dict:
    """(S, H, W, 3) consecutive images -> {'steps' (d_i), 'max', 'mean', 'spread',
    'max_over_mean'}."""
    d = np.sqrt(((images[1:] - images[:-1]) ** 2).mean(axis=(1, 2, 3)))
    mean = float(d.mean())
    return {
        "steps": [float(v) for v in d],
        "max": float(d.max()),
        "mean": mean,
        "spread": float(d.std() / mean) if mean > 0 else 0.0,
        "max_over_mean": float(d.max() / mean) if mean > 0 else 1.0,
    }


def interpolate_pair(bundle_or_model, flat_a: np.ndarray, flat_b: np.ndarray, steps: int = 9):
    """Both paths between two materials: {'latent'|'direct': (flats, images, smoothness)}."""
    enc, dec = _codec(bundle_or_model)
    z = enc(np.stack([flat_a, flat_b]))
    latent_flats = dec(lerp(z[0], z[1], steps))
    direct_flats = lerp(flat_a, flat_b, steps)
    out = {}
    for label, flats in (("latent", latent_flats), ("direct", direct_flats)):
        imgs = display_images(flats)
        out[label] = (flats, imgs, smoothness(imgs))
    return out


def _codec(obj):
    """(encode, decode) numpy functions of a Bundle or an NBRDFAutoencoder."""
    if hasattr(obj, "decode") and hasattr(obj, "materials"):
        return obj.encode, obj.decode
    from training.autoencoder.train import decode_numpy, encode_numpy

    return (lambda f: encode_numpy(obj, f)), (lambda z: decode_numpy(obj, z))


def plot_strips(results: dict[tuple[str, str], dict], path: Path) -> None:
    """PNG: per pair two rows (latent, direct) of renders, with the step changes in titles."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    pairs = list(results)
    steps = len(next(iter(results.values()))["latent"][1])
    fig, axes = plt.subplots(2 * len(pairs), steps, figsize=(1.1 * steps, 2.4 * len(pairs)))
    axes = np.atleast_2d(axes)
    for p, pair in enumerate(pairs):
        for r, label in enumerate(("latent", "direct")):
            _, imgs, sm = results[pair][label]
            for s in range(steps):
                ax = axes[2 * p + r, s]
                ax.imshow(np.clip(imgs[s], 0, 1))
                ax.set_xticks([])
                ax.set_yticks([])
            axes[2 * p + r, 0].set_ylabel(f"{label}\nmax {sm['max']:.3f}", fontsize=7)
        axes[2 * p, 0].set_title(f"{pair[0]} -> {pair[1]}", fontsize=8, loc="left")
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
