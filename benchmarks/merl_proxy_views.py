"""Where does a MERL-proxy refit lose SSIM? For one material and seed: the teacher (the released
network), its MERL table and the refit from that table (``nbrdf fit`` defaults, dim-material
rule included) rendered under the proxy protocol (``training.evaluate``: 128 px sphere, lights
at 0, 30, 60, 80 deg, the environment), shown in display space (gamma 2.2, brightened 4x so the
dim haze is visible) beside their local SSIM maps against the teacher (scikit-image, 7x7 window,
mean over RGB; dark = low SSIM).

Usage: python benchmarks/merl_proxy_views.py NAME [--seed S] [--set field=value ...]
Writes benchmarks/results/merl_views_NAME_sS.png and .json (per-view SSIM of table and refit;
with --set, the settings join the name, e.g. merl_views_NAME_sS_haze_eps=1e-5);
about 45 s per material on 2 cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import tempfile
from pathlib import Path

import numpy as np

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"


def _panel(views, rows, path: Path, title: str) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from skimage.metrics import structural_similarity

    from training.evaluate.protocol import display

    fig, ax = plt.subplots(len(views), 5, figsize=(12.5, 2.6 * len(views)))
    for i, v in enumerate(views):
        ref = display(rows["teacher"][v])
        ax[i, 0].imshow(np.clip(4 * ref, 0, 1))
        ax[i, 0].set_title(f"teacher, {v} (x4)", fontsize=8)
        for j, kind in enumerate(("table", "refit")):
            img = display(rows[kind][v])
            s, smap = structural_similarity(img, ref, channel_axis=-1, data_range=1.0, full=True)
            ax[i, 1 + j].imshow(np.clip(4 * img, 0, 1))
            ax[i, 1 + j].set_title(f"{kind}: SSIM {s:.4f}", fontsize=8)
            ax[i, 3 + j].imshow(smap.mean(-1), vmin=0.8, vmax=1.0, cmap="magma")
            ax[i, 3 + j].set_title(f"{kind}: SSIM map (0.8 to 1)", fontsize=8)
    for a in ax.flat:
        a.axis("off")
    fig.suptitle(title, fontsize=9)
    fig.tight_layout()
    fig.savefig(path, dpi=70)
    plt.close(fig)


def main() -> None:
    import torch

    from training.commands.fit import recipe_overrides
    from training.evaluate import image_metrics, render_views
    from training.evaluate.protocol import ProtocolConfig
    from training.fit import fit_to_file
    from training.fit.bench_merl import tabulate
    from training.fit.config import FitConfig
    from training.formats import keras_h5, load_weights, merl

    ap = argparse.ArgumentParser()
    ap.add_argument("name")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--data-dir", type=Path, default=Path("data"))
    args = ap.parse_args()
    torch.set_num_threads(2)
    proto = ProtocolConfig()
    cfg = dataclasses.replace(
        FitConfig(progress=False), seed=args.seed, **recipe_overrides(args.set)
    )
    teacher = keras_h5.read(args.data_dir / "nbrdf" / "merl" / f"{args.name}.h5")
    with tempfile.TemporaryDirectory() as tmp:
        table_path = next(tabulate([args.name], args.data_dir, Path(tmp)))
        model_path = Path(tmp) / "refit.nbrdf.json"
        report = fit_to_file(str(table_path), model_path, cfg)
        rows = {
            "teacher": render_views(teacher, proto),
            "table": render_views(merl.read(table_path), proto),
            "refit": render_views(load_weights(model_path), proto),
        }
    views = proto.views()
    scores = {
        kind: {v: image_metrics(rows[kind][v], rows["teacher"][v])["ssim"] for v in views}
        for kind in ("table", "refit")
    }
    stem = RESULTS / "_".join([f"merl_views_{args.name}_s{args.seed}", *args.set])
    mean = {k: float(np.mean(list(s.values()))) for k, s in scores.items()}
    _panel(
        views,
        rows,
        stem.with_suffix(".png"),
        f"{args.name}, seed {args.seed}: mean SSIM vs teacher, table {mean['table']:.4f}, "
        f"refit {mean['refit']:.4f} (lr {report['options']['lr']:g}, "
        f"median f cos {report['dim_rule']['median_f_cos']:.2g})",
    )
    doc = {
        "command": "python benchmarks/merl_proxy_views.py "
        + args.name
        + f" --seed {args.seed}"
        + "".join(f" --set {s}" for s in args.set),
        "ssim_by_view": scores,
        "ssim_mean": mean,
        "fit": {k: report[k] for k in ("seconds", "heldout_loss", "heldout_eq1", "dim_rule")},
        "recipe": report["options"],
    }
    stem.with_suffix(".json").write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps({"ssim_mean": mean, "ssim_by_view": scores}, indent=1))


if __name__ == "__main__":
    main()
