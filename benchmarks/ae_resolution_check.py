"""Autoencoder reconstructions at the training resolution and above: image metrics of each
test material's decoded bundle latent against its own network, at 64 and 256 px.

The autoencoder is trained on 64 x 64 renders; a renderer draws materials larger than that.
This shows how much of a material's look survives the latent at a size the loss never saw
(sharp highlights are the first to go), and in the 48 px window of a 512 px render around
the mirror highlight. Same protocol as Table 2 (``bench-ae``): sphere under a
directional light at 45 deg, display tonemapping, MAE / RMSE / SSIM over the whole image.

Usage: python benchmarks/ae_resolution_check.py [--bundle-dir DIR ...] [--out JSON]
(each bundle folder one row; default: the shipped bundle). About 20 s per bundle.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np
import torch

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
SIZES = (64, 256)
WINDOW = 48
"""side of the highlight window of a 512 px render (the training loss's patch, when used)"""


def evaluate(bundle_dir: Path | None, names: list[str], flat: np.ndarray) -> dict:
    from training.autoencoder.metrics import SphereRenderer, image_metrics
    from training.bundle import load_bundle

    bundle = load_bundle(bundle_dir)
    z = np.stack([np.asarray(bundle.material(n).latent, np.float32) for n in names])
    decoded = bundle.decode(z)
    row: dict = {"bundle": str(bundle_dir or "default"), "command": bundle.manifest.get("command")}
    for size in SIZES:
        r = SphereRenderer(size)
        m = image_metrics(r.render_numpy(decoded), r.render_numpy(flat))
        row[f"{size}px"] = {k: float(np.mean(v)) for k, v in m.items()}
        row[f"{size}px_per_material"] = {
            n: {k: float(v[i]) for k, v in m.items()} for i, n in enumerate(names)
        }
    m = image_metrics(highlight_window(decoded), highlight_window(flat))
    row["highlight_window"] = {k: float(np.mean(v)) for k, v in m.items()}
    row["highlight_window_per_material"] = {
        n: {k: float(v[i]) for k, v in m.items()} for i, n in enumerate(names)
    }
    return row


def highlight_window(flat: np.ndarray) -> np.ndarray:
    """(K, 48, 48, 3) linear radiance of the 48 px window of a 512 px render around the mirror
    highlight (``training.autoencoder.metrics.highlight_patch_inputs``)."""
    from training.autoencoder.metrics import highlight_patch_inputs, shared_input_forward

    x, cos = highlight_patch_inputs(WINDOW, 512, 45.0)
    with torch.no_grad():
        f = shared_input_forward(torch.as_tensor(flat, dtype=torch.float32), x)
    return (f * cos[:, None]).reshape(len(flat), WINDOW, WINDOW, 3).numpy()


def main() -> None:
    from training.autoencoder.data import load_split
    from training.library import Library

    ap = argparse.ArgumentParser()
    ap.add_argument("--bundle-dir", type=Path, action="append", default=None)
    ap.add_argument("--out", type=Path, default=RESULTS / "ae_resolution_check.json")
    ap.add_argument("--data-dir", type=Path, default=None)
    args = ap.parse_args()
    torch.set_num_threads(1)
    names = load_split()["test"]
    lib = Library(args.data_dir)
    flat = np.stack([lib.load(n).flat() for n in names]).astype(np.float32)
    rows = [evaluate(d, names, flat) for d in (args.bundle_dir or [None])]
    doc = {
        "command": "python benchmarks/ae_resolution_check.py"
        + "".join(f" --bundle-dir {d}" for d in (args.bundle_dir or [])),
        "protocol": "test split (20 MERL), decoded bundle latent vs own network, light 45 deg",
        "rows": rows,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    for r in rows:
        cells = "  ".join(
            f"{s}px MAE {r[f'{s}px']['mae']:.4f} RMSE {r[f'{s}px']['rmse']:.4f} "
            f"SSIM {r[f'{s}px']['ssim']:.4f}"
            for s in SIZES
        )
        hw = r["highlight_window"]
        cells += (
            f"  highlight window MAE {hw['mae']:.4f} RMSE {hw['rmse']:.4f} SSIM {hw['ssim']:.4f}"
        )
        print(f"{r['bundle']}: {cells}")


if __name__ == "__main__":
    main()
