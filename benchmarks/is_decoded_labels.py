"""What the latent knows about lobe sharpness: sampling labels of each MERL material's own
NBRDF against those of its autoencoder reconstruction (the bundle's latent, decoded).

The predictor maps a latent to sampling parameters. If the decoded network of a latent has a
much broader lobe than the material's own network, the latent does not carry the sharpness,
and no predictor trained on it can recover it for unseen materials. Per material this fits the
labels (``training.importance.labels.fit_labels``, the same objective and search as
``nbrdf is-labels``) of decode(latent) and compares them with the stored labels of the
original weights (``is_labels.json``).

Usage: python benchmarks/is_decoded_labels.py [--threads 1]
Writes benchmarks/results/is_decoded_labels.json (about 1 minute for the 100 MERL materials).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np
import torch

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"


def main() -> None:
    from tqdm.auto import tqdm

    from training.autoencoder.data import load_split
    from training.bundle import load_bundle
    from training.importance import load_labels
    from training.importance.labels import LabelConfig, fit_labels

    ap = argparse.ArgumentParser()
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--out", type=Path, default=RESULTS / "is_decoded_labels.json")
    ap.add_argument("--bundle-dir", type=Path, default=None, help="default: the shipped bundle")
    args = ap.parse_args()
    torch.set_num_threads(args.threads)

    labels = load_labels()
    split = load_split()
    bundle = load_bundle(args.bundle_dir)
    rows = []
    for part in ("train", "test"):
        names = [n for n in split[part] if n in labels]
        z = np.stack([np.asarray(bundle.material(n).latent, np.float32) for n in names])
        decoded = bundle.decode(z).astype(np.float64)
        bar = tqdm(total=len(names), desc=f"labels of decoded {part}", leave=False, disable=None)
        fitted = {}
        for s in range(0, len(names), 10):  # chunks keep the view set's memory small
            part_names = names[s : s + 10]
            fitted.update(fit_labels(decoded[s : s + 10], part_names, LabelConfig(), bar))
        bar.close()
        for n in names:
            own, dec = labels[n]["phong"], fitted[n]["phong"]
            rows.append(
                {
                    "name": n,
                    "split": part,
                    "phong_exponent_own": own["exponent"],
                    "phong_exponent_decoded": dec["exponent"],
                    "phong_weight_own": own["weight"],
                    "phong_weight_decoded": dec["weight"],
                    "ggx_alpha_own": labels[n]["ggx"]["alpha"],
                    "ggx_alpha_decoded": fitted[n]["ggx"]["alpha"],
                }
            )

    def summary(sel: list[dict]) -> dict:
        own = np.array([r["phong_exponent_own"] for r in sel])
        dec = np.array([r["phong_exponent_decoded"] for r in sel])
        sharp = own >= 1000
        return {
            "n": len(sel),
            "median_abs_dlog10_exponent": float(np.median(np.abs(np.log10(dec / own)))),
            "n_own_exponent_at_least_1000": int(sharp.sum()),
            "max_decoded_exponent": float(dec.max()),
            "median_decoded_over_own_where_own_at_least_1000": (
                float(np.median(dec[sharp] / own[sharp])) if sharp.any() else None
            ),
            "spearman_log_exponent": float(np.corrcoef(_rank(own), _rank(dec))[0, 1]),
        }

    doc = {
        "command": "python benchmarks/is_decoded_labels.py"
        + (f" --bundle-dir {args.bundle_dir}" if args.bundle_dir else ""),
        "bundle": str(args.bundle_dir or "default"),
        "bundle_latents": "refined (the bundle's own)",
        "label_config": LabelConfig().to_dict(),
        "summary": {
            part: summary([r for r in rows if r["split"] == part]) for part in ("train", "test")
        },
        "materials": rows,
    }
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps(doc["summary"], indent=1))
    sharp = sorted(rows, key=lambda r: -r["phong_exponent_own"])[:8]
    for r in sharp:
        print(
            f"{r['name']:28s} {r['split']:5s} exponent own {r['phong_exponent_own']:8.0f}"
            f"  decoded {r['phong_exponent_decoded']:6.0f}"
            f"  (x{r['phong_exponent_decoded'] / r['phong_exponent_own']:.2f},"
            f" {math.log10(r['phong_exponent_decoded'] / r['phong_exponent_own']):+.2f} dex)"
        )


def _rank(a: np.ndarray) -> np.ndarray:
    return np.argsort(np.argsort(a)).astype(np.float64)


if __name__ == "__main__":
    main()
