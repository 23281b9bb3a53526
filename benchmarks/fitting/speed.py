"""``nbrdf bench-fit speed``: the paper's recipe (Adam, batch 512, lr 5e-4, constant, Keras
init) against the recommended optimiser recipe, run by the same code on the same training and
held-out sets (Rusinkiewicz sampling), both on the paper's loss (Eq. 1 alone: this compares
optimisers, not losses), plus the recommended default (haze term, straight-through gradient) for
its wall time and its own time to the paper recipe's held-out Eq. 1 loss (it optimises Eq. 1
plus the haze term, so it may end above that loss on Eq. 1 alone).

Speed-up = (paper recipe's seconds for the epochs it ran) / (seconds the recommended recipe
needs to reach the paper recipe's final held-out loss). When ``--paper-epochs`` is below 100
the paper recipe is cut short: the comparison is then to the loss it reached in those epochs
(``paper_epochs_run``), and the 100-epoch time is only a linear extrapolation
(``paper_seconds_100_extrapolated``), reported as such."""

from __future__ import annotations

import json
import time
from pathlib import Path

import numpy as np

from training.fit.config import FitConfig, paper_config


def _curve(res) -> list[tuple[float, float]]:
    """(seconds, held-out Eq. 1) per epoch of a single-material FitResult."""
    return [(h["seconds"], h["heldout_eq1"][0]) for h in res.history]


def _seconds_to(res, target: float) -> float | None:
    """Seconds at the end of the first epoch whose held-out Eq. 1 is at or below target."""
    return next((t for t, loss in _curve(res) if loss <= target), None)


def _ratio(paper_seconds: float, seconds: float | None) -> float | None:
    return round(paper_seconds / seconds, 2) if seconds else None


def run(
    sources: list[str], out: Path, paper_epochs: int = 100, seed: int = 0, command: str = ""
) -> dict:
    import torch

    from training.fit.run import machine, sets_for
    from training.fit.sources import open_source
    from training.fit.train import fit_sets

    torch.set_num_threads(2)
    doc = json.loads(out.read_text()) if out.is_file() else {"materials": {}}
    for spec in sources:
        src = open_source(spec)
        t0 = time.perf_counter()
        base = dict(seed=seed, sampling="rusinkiewicz", haze_eps=None, progress=False)
        train, held = sets_for(src.brdf, FitConfig(**base), src.spec)
        data_s = time.perf_counter() - t0
        paper = fit_sets(
            [train],
            [held],
            paper_config(max_epochs=paper_epochs, seed=seed, progress=False),
            desc=f"{src.name} paper",
        )
        fast = fit_sets([train], [held], FitConfig(**base), desc=f"{src.name} ours-eq1")
        d_cfg = FitConfig(seed=seed, progress=False)  # the default, on its own training set
        d_train, d_held = sets_for(src.brdf, d_cfg, src.spec)
        default = fit_sets([d_train], [d_held], d_cfg, desc=f"{src.name} ours-default")
        target = paper.heldout_eq1[0]
        hit, d_hit = _seconds_to(fast, target), _seconds_to(default, target)
        row = {
            "data_seconds": round(data_s, 2),
            "paper_seconds": round(paper.seconds, 2),
            "paper_epochs_run": paper.epochs,
            "paper_seconds_100_extrapolated": round(paper.seconds * 100 / paper.epochs, 2),
            "paper_heldout_eq1": target,
            "paper_curve": _curve(paper),
            "ours_seconds": round(fast.seconds, 2),
            "ours_epochs": fast.epochs,
            "ours_stopped": fast.stopped,
            "ours_heldout_eq1": fast.heldout_eq1[0],
            "ours_curve": _curve(fast),
            "ours_seconds_to_paper_loss": hit,
            "speedup_to_paper_loss": _ratio(paper.seconds, hit),
            "default_seconds": round(default.seconds, 2),
            "default_heldout_eq1": default.heldout_eq1[0],
            "default_curve": _curve(default),
            "default_seconds_to_paper_loss": d_hit,
            "default_speedup_to_paper_loss": _ratio(paper.seconds, d_hit),
            "command": command,
            "machine": machine(),
        }
        print(json.dumps({k: v for k, v in row.items() if "curve" not in k}), flush=True)
        doc["materials"][src.name] = row
        rows = list(doc["materials"].values())
        hits = [r["speedup_to_paper_loss"] for r in rows]
        d_hits = [r.get("default_speedup_to_paper_loss") for r in rows]
        doc["summary"] = {
            "median_paper_seconds": float(np.median([r["paper_seconds"] for r in rows])),
            "paper_epochs_run": sorted({r["paper_epochs_run"] for r in rows}),
            "median_ours_seconds": float(np.median([r["ours_seconds"] for r in rows])),
            "median_default_seconds": float(np.median([r["default_seconds"] for r in rows])),
            "median_speedup_to_paper_loss": float(np.median([h or 0.0 for h in hits])),
            "ours_reaches_paper_loss_on": sum(h is not None for h in hits),
            "median_default_speedup_to_paper_loss": float(np.median([h or 0.0 for h in d_hits])),
            "default_reaches_paper_loss_on": sum(h is not None for h in d_hits),
            "n": len(rows),
            "threads": 2,
        }
        doc["recipes"] = {
            "paper": paper_config(max_epochs=paper_epochs, seed=seed).to_dict(),
            "ours": FitConfig(**base).to_dict(),
            "default": FitConfig(seed=seed).to_dict(),
        }
        out.parent.mkdir(parents=True, exist_ok=True)
        out.write_text(json.dumps(doc, indent=1))
        chart(doc, out.with_suffix(".png"))
    return doc


def chart(doc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(7, 4.2))
    for j, (name, r) in enumerate(sorted(doc["materials"].items())):
        color = f"C{j}"
        for key, style in (("paper_curve", ":"), ("ours_curve", "-"), ("default_curve", "--")):
            if not r.get(key):
                continue
            t, loss = zip(*r[key])
            ax.plot(t, loss, style, color=color, label=f"{name} {key.split('_')[0]}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("seconds (2 CPU threads)")
    ax.set_ylabel("held-out loss (Eq. 1)")
    ax.set_title(
        "Time to accuracy: paper recipe (dotted), ours on Eq. 1 (solid), default (dashed)",
        fontsize=9,
    )
    ax.legend(fontsize=6, ncol=2)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)
