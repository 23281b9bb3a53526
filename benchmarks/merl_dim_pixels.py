"""Where in value does a MERL-proxy refit lose its SSIM? For each material and seed: the teacher
(the released network) is tabulated to a MERL table and refitted with ``nbrdf fit`` defaults
(dim-material rule included), as in ``nbrdf bench-fit merl``. Then, per protocol view
(``training.evaluate``: lights at 0, 30, 60, 80 deg, i.e. theta_d = 0, 15, 30, 40 deg at every
pixel, and the environment), the refit's SSIM against the teacher three ways:
- as rendered;
- "zeroed": the refit's pixels set to 0 where the teacher's linear radiance is exactly 0 (the
  teacher's output clamp max(exp(x) - 1, 0) at work);
- "dim fixed": the refit's pixels replaced by the teacher's where the teacher's linear radiance
  is below ``--dim`` (default 1e-4, display value 0.015 after gamma 2.2).
And in BRDF space, on the held-out pairs (Rusinkiewicz-uniform): the share of pairs where the
teacher is exactly 0 (mean of RGB), and the share of those where the refit is above 1e-6
("leaks"), by 10-degree bins of theta_d and theta_h.

Usage: python benchmarks/merl_dim_pixels.py [NAME ...] [--seed S] [--dim V]
--out benchmarks/results/merl_dim_pixels.json (PNG beside it); about 40 s per material on
2 cores.
"""

from __future__ import annotations

import argparse
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))

LEAK = 1e-6
"""a refit value f cos theta_i above this where the teacher is 0 counts as a leak"""


def view_scores(teacher_views: dict, refit_views: dict, dim: float) -> dict:
    """Per view: SSIM as rendered, zeroed where the teacher is 0, dim pixels fixed."""
    from training.evaluate import image_metrics

    out = {}
    for view, ref in teacher_views.items():
        fit = refit_views[view]
        zero = ref <= 0.0
        zeroed = np.where(zero, 0.0, fit)
        fixed = np.where(ref < dim, ref, fit)
        out[view] = {
            "ssim": image_metrics(fit, ref)["ssim"],
            "ssim_zeroed": image_metrics(zeroed, ref)["ssim"],
            "ssim_dim_fixed": image_metrics(fixed, ref)["ssim"],
            "teacher_zero_share": float(zero.mean()),
            "teacher_dim_share": float((ref < dim).mean()),
        }
    return out


def leaks(x: np.ndarray, fc_true: np.ndarray, fc_fit: np.ndarray) -> dict:
    """Teacher-zero pairs and the refit's leaks there, by theta_d and theta_h (degrees)."""
    theta_h = np.degrees(np.arccos(np.clip(x[:, 2], -1.0, 1.0)))
    theta_d = np.degrees(np.arccos(np.clip(x[:, 5], -1.0, 1.0)))
    zero = fc_true.mean(1) <= 0.0
    leak = zero & (fc_fit.mean(1) > LEAK)
    out = {
        "teacher_zero_share": float(zero.mean()),
        "leak_share_of_zero": float(leak.sum() / max(zero.sum(), 1)),
    }
    for key, angle in (("by_theta_d", theta_d), ("by_theta_h", theta_h)):
        rows = []
        for lo in range(0, 90, 10):
            m = zero & (angle >= lo) & (angle < lo + 10)
            rows.append(
                {
                    "from_deg": lo,
                    "zero_pairs": int(m.sum()),
                    "leak_share": float(leak[m].mean()) if m.any() else None,
                }
            )
        out[key] = rows
    return out


def chart(doc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(doc["materials"])
    fig, axes = plt.subplots(2, len(names), figsize=(4.4 * len(names), 6.4), squeeze=False)
    for i, name in enumerate(names):
        row = doc["materials"][name]
        views = list(row["views"])
        ax = axes[0, i]
        xs = np.arange(len(views))
        for j, (key, label) in enumerate(
            (
                ("ssim", "refit"),
                ("ssim_zeroed", "refit, 0 where teacher is 0"),
                ("ssim_dim_fixed", f"refit, teacher's pixels below {doc['dim']:g}"),
            )
        ):
            ax.bar(xs + (j - 1) * 0.27, [row["views"][v][key] for v in views], 0.27, label=label)
        ax.plot(xs, [row["table_views"][v] for v in views], "k_", ms=14, label="table")
        ax.axhline(0.995, color="C3", ls="--", lw=1)
        ax.set_ylim(0.95, 1.0)
        ax.set_xticks(xs)
        ax.set_xticklabels(views, fontsize=8)
        ax.set_title(f"{name}, seed {doc['seed']}: SSIM vs teacher by view", fontsize=9)
        ax.legend(fontsize=6, loc="lower left")
        ax = axes[1, i]
        bins = row["leaks"]["by_theta_d"]
        ax.bar(
            [b["from_deg"] + 5 for b in bins],
            [b["leak_share"] or 0.0 for b in bins],
            8,
            color="C1",
        )
        ax.set_xlabel("theta_d (deg)")
        ax.set_ylabel(f"share of teacher-zero pairs\nwhere refit f cos > {LEAK:g}")
        ax.set_title(
            f"teacher exactly 0 on {row['leaks']['teacher_zero_share']:.0%} of held-out pairs",
            fontsize=9,
        )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> None:
    import dataclasses

    import torch

    from benchmarks.fitting.merl import tabulate
    from training.evaluate import image_metrics, render_views
    from training.evaluate.protocol import ProtocolConfig
    from training.fit.config import FitConfig
    from training.fit.run import dim_rule, sets_for
    from training.fit.train import fit_sets
    from training.formats import keras_h5, merl

    ap = argparse.ArgumentParser()
    ap.add_argument("names", nargs="*", default=["chrome-steel", "black-obsidian"])
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--dim", type=float, default=1e-4)
    ap.add_argument("--data-dir", type=Path, default=Path("data"))
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    torch.set_num_threads(2)
    proto = ProtocolConfig()
    cfg = dataclasses.replace(FitConfig(progress=False), seed=args.seed)
    doc = {"command": "python " + " ".join(sys.argv), "seed": args.seed, "dim": args.dim}
    doc.update(leak_threshold=LEAK, materials={})
    with tempfile.TemporaryDirectory() as tmp:
        for name, path in zip(args.names, tabulate(args.names, args.data_dir, Path(tmp))):
            teacher = keras_h5.read(args.data_dir / "nbrdf" / "merl" / f"{name}.h5")
            table = merl.read(path)
            teacher_views = render_views(teacher, proto)
            table_views = render_views(table, proto)
            train, held = sets_for(table, cfg, name)
            used, rule = dim_rule(cfg, train)
            result = fit_sets([train], [held], used, desc=name)
            refit = result.model(0).to_weights(name=name)
            views = view_scores(teacher_views, render_views(refit, proto), args.dim)
            x = held.x.numpy()
            fc_true = np.expm1(held.target.numpy())
            fc_fit = refit.evaluate(x) * held.cos_i.numpy()
            row = {
                "dim_rule": rule,
                "heldout": result.heldout_loss[0],
                "ssim": float(np.mean([v["ssim"] for v in views.values()])),
                "ssim_zeroed": float(np.mean([v["ssim_zeroed"] for v in views.values()])),
                "ssim_dim_fixed": float(np.mean([v["ssim_dim_fixed"] for v in views.values()])),
                "table_views": {
                    v: image_metrics(table_views[v], teacher_views[v])["ssim"]
                    for v in teacher_views
                },
                "views": views,
                "leaks": leaks(x, fc_true, fc_fit),
            }
            print(
                name,
                {k: round(row[k], 4) for k in ("ssim", "ssim_zeroed", "ssim_dim_fixed")},
                "leaks",
                round(row["leaks"]["leak_share_of_zero"], 3),
                flush=True,
            )
            doc["materials"][name] = row
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(json.dumps(doc, indent=1) + "\n")
            chart(doc, args.out.with_suffix(".png"))


if __name__ == "__main__":
    main()
