"""How much does a MERL-proxy refit depend on its start? For each material: the released network
(the teacher) is tabulated to a MERL table as in ``nbrdf bench-fit merl``, then refitted from
K Glorot inits (seeds 100 * seed + j) as one stacked fit on the same pairs (``nbrdf fit``
defaults, dim-material rule included, ``--set`` overrides on top), and each refit is scored
against the teacher (``training.evaluate``). Per init: SSIM, the held-out objective and Eq. 1,
the hidden units alive on the held-out inputs, the units revived. ``--teacher-init`` adds one
fit that starts from the teacher's own weights (is it the objective or the search that fails?;
``--teacher-lr`` sets its peak rate; best_epoch 0 means no epoch beat the teacher itself).

Usage: python benchmarks/fit_init_spread.py NAME... [--seed S] [--k K] [--set field=value ...]
[--teacher-init [--teacher-lr LR]] --out benchmarks/results/fit_init_spread_TAG.json (PNG
beside it); about 70 s per material for K = 6 on 2 cores.
"""

from __future__ import annotations

import argparse
import dataclasses
import json
import sys
import tempfile
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parents[1]))


def alive_units(model, x) -> list[int]:
    """Per hidden layer, the units active on at least one row of x (N, 6)."""
    import torch

    out, h = [], x
    with torch.no_grad():
        for layer in model.layers[:-1]:
            h = torch.relu(layer(h))
            out.append(int((h > 0).any(0).sum()))
    return out


def chart(doc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    names = list(doc["materials"])
    fig, ax = plt.subplots(figsize=(2.2 + 1.6 * len(names), 3.6))
    for i, name in enumerate(names):
        s = [r["ssim"] for r in doc["materials"][name]["inits"]]
        ax.plot(np.full(len(s), i) + np.linspace(-0.15, 0.15, len(s)), s, "o", ms=4, color="C0")
        t = doc["materials"][name].get("teacher_init")
        if t:
            ax.plot([i + 0.25], [t["ssim"]], "*", ms=9, color="C2")
    ax.axhline(0.995, color="C3", ls="--", lw=1, label="goal 0.995")
    ax.set_xticks(range(len(names)))
    ax.set_xticklabels(names, fontsize=8)
    ax.set_ylabel("SSIM vs teacher")
    title = f"{doc['k']} inits, seed {doc['seed']}, set {doc['set'] or 'defaults'}"
    ax.set_title(title + " (star: from the teacher's weights)", fontsize=8)
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def main() -> None:
    import torch

    from training.commands.fit import recipe_overrides
    from training.evaluate import evaluate, render_views
    from training.evaluate.protocol import ProtocolConfig
    from training.fit.bench_merl import tabulate
    from training.fit.config import FitConfig
    from training.fit.run import dim_rule, sets_for
    from training.fit.train import fit_sets, init_flat, objective
    from training.formats import keras_h5, merl

    ap = argparse.ArgumentParser()
    ap.add_argument("names", nargs="+")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--k", type=int, default=6)
    ap.add_argument("--set", action="append", default=[], metavar="FIELD=VALUE")
    ap.add_argument("--teacher-init", action="store_true")
    ap.add_argument(
        "--teacher-lr",
        type=float,
        default=None,
        help="peak lr of the fit from the teacher's weights (default: the recipe's)",
    )
    ap.add_argument("--data-dir", type=Path, default=Path("data"))
    ap.add_argument("--out", type=Path, required=True)
    args = ap.parse_args()
    torch.set_num_threads(2)
    proto = ProtocolConfig()
    cfg = dataclasses.replace(
        FitConfig(progress=False), seed=args.seed, **recipe_overrides(args.set)
    )
    doc = {"command": "python " + " ".join(sys.argv), "k": args.k, "seed": args.seed}
    doc.update(set=args.set, materials={})
    with tempfile.TemporaryDirectory() as tmp:
        for name, path in zip(args.names, tabulate(args.names, args.data_dir, Path(tmp))):
            teacher = keras_h5.read(args.data_dir / "nbrdf" / "merl" / f"{name}.h5")
            ref_views = render_views(teacher, proto)
            train, held = sets_for(merl.read(path), cfg, name)
            used, rule = dim_rule(cfg, train)
            init = torch.cat(
                [init_flat(1, used.hidden, used.init, 100 * args.seed + j) for j in range(args.k)]
            )
            result = fit_sets([train] * args.k, [held] * args.k, used, init=init, desc=name)
            inits = []
            for j in range(args.k):
                model = result.model(j)
                s = evaluate(model.to_weights(name=name), teacher, proto, ref_views)["summary"]
                inits.append(
                    {
                        "init_seed": 100 * args.seed + j,
                        "ssim": s["ssim"],
                        "heldout": result.heldout_loss[j],
                        "heldout_eq1": result.heldout_eq1[j],
                        "alive_units": alive_units(model, held.x),
                        "revived": result.revived[j],
                    }
                )
                print(name, inits[-1], flush=True)
            ssim = np.array([r["ssim"] for r in inits])
            pick = int(np.argmin([r["heldout"] for r in inits]))
            row = {
                "inits": inits,
                "dim_rule": rule,
                "recipe": used.to_dict(),
                "stack_seconds": round(result.seconds, 1),
                "ssim_mean": float(ssim.mean()),
                "ssim_min": float(ssim.min()),
                "ssim_max": float(ssim.max()),
                "ssim_of_lowest_heldout": float(ssim[pick]),
            }
            if args.teacher_init:
                flat0 = torch.from_numpy(np.asarray(teacher.flat(), dtype=np.float32))[None]
                pred = torch.from_numpy(teacher.evaluate(held.x.numpy())).float()
                haze = None
                if used.haze_eps is not None:
                    haze = torch.log(used.haze_eps + torch.expm1(held.target))[None]
                pred = pred[None]
                t_cfg = (
                    used
                    if args.teacher_lr is None
                    else dataclasses.replace(used, lr=args.teacher_lr)
                )
                r = fit_sets([train], [held], t_cfg, init=flat0, desc=f"{name} from teacher")
                s = evaluate(r.model(0).to_weights(name=name), teacher, proto, ref_views)
                row["teacher_init"] = {
                    "ssim": s["summary"]["ssim"],
                    "heldout": r.heldout_loss[0],
                    "heldout_of_teacher": float(
                        objective(pred, held.cos_i[None], held.target[None], haze, used)[0][0]
                    ),
                    "best_epoch": r.best_epoch[0],
                    "lr": t_cfg.lr,
                }
                print(name, "teacher init", row["teacher_init"], flush=True)
            doc["materials"][name] = row
            args.out.parent.mkdir(parents=True, exist_ok=True)
            args.out.write_text(json.dumps(doc, indent=1))
            chart(doc, args.out.with_suffix(".png"))


if __name__ == "__main__":
    main()
