"""Markdown tables for docs/results.md ("## Fitting") from benchmarks/results/fit_*.json.

.venv/bin/python benchmarks/fit_tables.py
"""

from __future__ import annotations

import json
from pathlib import Path

R = Path(__file__).resolve().parent / "results"


def _load(name: str):
    p = R / name
    return json.loads(p.read_text()) if p.is_file() else None


def accuracy() -> None:
    doc = _load("fit_accuracy.json")
    if not doc:
        return
    print(
        "| material | method | SSIM (mean of 5 views) | SSIM dir | SSIM env | MAE | RMSE | "
        "log-L1 (Eq. 1) | bytes |"
    )
    print("|---|---|---|---|---|---|---|---|---|")
    for name, r in sorted(doc["materials"].items()):
        for m, v in r["methods"].items():
            s = v["summary"]
            print(
                f"| {name} | {m} | {s['ssim']:.4f} | {s['ssim_directional']:.4f} | "
                f"{s['ssim_env']:.4f} | {s['mae']:.5f} | {s['rmse']:.5f} | {s['log_l1']:.5f} | "
                f"{v.get('memory_bytes', '')} |"
            )
    print()
    print("| method (mean over materials) | n | MAE | RMSE | SSIM | SSIM dir | SSIM env |")
    print("|---|---|---|---|---|---|---|")
    for m, s in doc["table"].items():
        print(
            f"| {m} | {s['n']} | {s['mae']:.5f} | {s['rmse']:.5f} | {s['ssim']:.4f} | "
            f"{s['ssim_directional']:.4f} | {s['ssim_env']:.4f} |"
        )
    print()
    print("Goals:", json.dumps(doc["goals"]))
    print()


def speed() -> None:
    doc = _load("fit_speed.json")
    if not doc:
        return
    print(
        "| material | paper recipe, 100 epochs: s, held-out Eq. 1 | ours on Eq. 1, 60 epochs: s, "
        "held-out Eq. 1 | ours reaches the paper's loss at | speed-up | default (haze term): s, "
        "held-out Eq. 1, reaches the paper's loss at |"
    )
    print("|---|---|---|---|---|---|")
    for name, r in sorted(doc["materials"].items()):
        hit, d_hit = r["ours_seconds_to_paper_loss"], r.get("default_seconds_to_paper_loss")
        ours_at = f"{hit:.1f} s" if hit else "never"
        speedup = f"**{r['speedup_to_paper_loss']:.1f}x**" if hit else "-"
        default_at = "never"
        if d_hit:
            default_at = f"{d_hit:.1f} s ({r['default_speedup_to_paper_loss']:.0f}x)"
        print(
            f"| {name} | {r['paper_seconds']:.1f} s, {r['paper_heldout_eq1']:.5f} | "
            f"{r['ours_seconds']:.1f} s, {r['ours_heldout_eq1']:.5f} | {ours_at} | {speedup} | "
            f"{r['default_seconds']:.1f} s, {r['default_heldout_eq1']:.5f}, {default_at} |"
        )
    print()
    print("Summary:", json.dumps(doc["summary"]))
    print()


def sizes() -> None:
    """Size sweep (``nbrdf bench-fit sizes``): one row per network, then the analytic models."""
    doc = _load("fit_sizes.json")
    if not doc:
        return
    print(
        "| network | bytes | mult-adds | s / 1e6 evals (min to max) | mean SSIM | 1 - SSIM | "
        "worst material |"
    )
    print("|---|---|---|---|---|---|---|")
    rows = sorted(doc["sizes"].values(), key=lambda r: (len(r["hidden"]), r["memory_bytes"]))
    for r in rows:
        worst = min(range(len(r["per_material_ssim"])), key=lambda j: r["per_material_ssim"][j])
        print(
            f"| {'x'.join(map(str, r['hidden']))} | {r['memory_bytes']} | {r['mult_adds']} | "
            f"{_cost(r)} | {r['ssim']:.4f} | {1 - r['ssim']:.4f} | "
            f"{doc['materials'][worst]} {r['per_material_ssim'][worst]:.3f} |"
        )
    if "released_21x21_ssim" in doc:
        s = doc["released_21x21_ssim"]
        print(f"| released 21x21 | 2700 | 630 | - | {s:.4f} | {1 - s:.4f} | |")
    for m, r in doc.get("analytic", {}).items():
        print(
            f"| {m} | {r['memory_bytes']} | - | {_cost(r)} | "
            f"{r['ssim']:.4f} | {1 - r['ssim']:.4f} | |"
        )
    print()


def _cost(r: dict) -> str:
    lo_hi = r.get("seconds_per_million_range")
    rng = f" ({lo_hi[0]:.3f} to {lo_hi[1]:.3f})" if lo_hi else ""
    return f"{r['seconds_per_million']:.3f}{rng}"


def sampling_seeds() -> None:
    """Rusinkiewicz (``ours``) against hemisphere sampling, per material and seed: seed 0 from
    ``fit_accuracy.json``, seeds 1 and 2 from ``fit_sampling_seed{1,2}.json``."""
    docs = {0: _load("fit_accuracy.json")}
    docs.update({s: _load(f"fit_sampling_seed{s}.json") for s in (1, 2)})
    docs = {s: d for s, d in docs.items() if d}
    if len(docs) < 2:
        return
    seeds = sorted(docs)
    print("| material | " + " | ".join(f"seed {s}: ours / hemisphere" for s in seeds) + " |")
    print("|---|" + "---|" * len(seeds))
    wins = {s: 0 for s in seeds}
    for name in sorted(docs[seeds[0]]["materials"]):
        cells = []
        for s in seeds:
            m = docs[s]["materials"][name]["methods"]
            a, b = m["ours"]["summary"]["ssim"], m["ours-hemisphere"]["summary"]["ssim"]
            wins[s] += a > b
            cells.append(f"{'**' if a > b else ''}{a:.4f}{'**' if a > b else ''} / {b:.4f}")
        print(f"| {name} | " + " | ".join(cells) + " |")
    print("| Rusinkiewicz wins | " + " | ".join(f"{wins[s]} of 5" for s in seeds) + " |")
    means = []
    for s in seeds:
        t = docs[s]["table"]
        means.append(f"{t['ours']['ssim']:.4f} / {t['ours-hemisphere']['ssim']:.4f}")
    print("| mean over materials | " + " | ".join(means) + " |")
    print()


def simple(name: str) -> None:
    doc = _load(name)
    if doc:
        print(
            f"{name}:",
            json.dumps(doc.get("summary", {k: v for k, v in doc.items() if k != "recipe"}))[:2000],
        )
        print()


def main() -> None:
    accuracy()
    sampling_seeds()
    speed()
    for n in ("fit_merl.json", "fit_batch.json"):
        simple(n)
    sizes()


if __name__ == "__main__":
    main()
