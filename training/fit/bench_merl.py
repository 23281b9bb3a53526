"""``nbrdf bench-fit merl``: the MERL-format proxy. Each released MERL NBRDF (the teacher) is
tabulated to a MERL ``.binary`` in a temporary folder, refitted from that file with the
recommended recipe, and the refit is scored against the teacher (goal: SSIM >= 0.995).
``nbrdf bench-fit batch``: the same binaries fitted with ``fit-batch`` against one at a time,
with a fixed epoch count so both do the same work (materials per minute)."""

from __future__ import annotations

import json
import tempfile
from pathlib import Path

import numpy as np

from training.fit.config import FitConfig

DEFAULT_MERL = (
    "blue-acrylic",
    "gold-metallic-paint",
    "chrome-steel",
    "white-fabric",
    "red-plastic",
    "pearl-paint",
    "nickel",
    "green-latex",
    "two-layer-gold",
    "black-obsidian",
    "alum-bronze",
    "pink-felt",
)


def tabulate(names, data_dir: Path, folder: Path) -> list[Path]:
    from training.formats import keras_h5, merl

    paths = []
    for name in names:
        teacher = keras_h5.read(data_dir / "nbrdf" / "merl" / f"{name}.h5")
        path = folder / f"{name}.binary"
        merl.MerlTable.tabulate(teacher.fr, name=name).write(path)
        paths.append(path)
    return paths


def run_proxy(names, data_dir: Path, out: Path, proto, cfg: FitConfig) -> dict:
    import torch

    from training.evaluate import evaluate
    from training.fit import fit_to_file
    from training.formats import keras_h5, load_weights

    torch.set_num_threads(cfg.threads)
    rows = {}
    with tempfile.TemporaryDirectory() as tmp:
        for name, path in zip(names, tabulate(names, data_dir, Path(tmp))):
            rep = fit_to_file(str(path), Path(tmp) / f"{name}.nbrdf.json", cfg)
            fit = load_weights(Path(tmp) / f"{name}.nbrdf.json")
            teacher = keras_h5.read(data_dir / "nbrdf" / "merl" / f"{name}.h5")
            s = evaluate(fit, teacher, proto)["summary"]
            rows[name] = {
                "ssim": s["ssim"],
                "ssim_directional": s["ssim_directional"],
                "ssim_env": s["ssim_env"],
                "mae": s["mae"],
                "log_l1": s["log_l1"],
                "fit_seconds": rep["seconds"],
                "epochs": rep["epochs"],
                "heldout_loss": rep["heldout_loss"],
            }
            print(
                f"{name:24s} SSIM {s['ssim']:.4f} MAE {s['mae']:.5f} fit {rep['seconds']:.1f}s",
                flush=True,
            )
            doc = {
                "materials": rows,
                "recipe": cfg.to_dict(),
                "protocol": proto.__dict__,
                "summary": {
                    "mean_ssim": float(np.mean([r["ssim"] for r in rows.values()])),
                    "min_ssim": float(min(r["ssim"] for r in rows.values())),
                    "all_at_least_0.995": all(r["ssim"] >= 0.995 for r in rows.values()),
                    "n": len(rows),
                },
            }
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(json.dumps(doc, indent=1))
    return doc


def run_batch(names, data_dir: Path, out: Path, epochs: int, cfg: FitConfig) -> dict:
    from training.fit.run import sets_for
    from training.fit.sources import open_source
    from training.fit.train import fit_sets

    cfg = FitConfig(
        **{**cfg.to_dict(), "hidden": tuple(cfg.hidden), "max_epochs": epochs, "patience": None}
    )
    with tempfile.TemporaryDirectory() as tmp:
        srcs = [open_source(str(p)) for p in tabulate(names, data_dir, Path(tmp))]
        sets = [sets_for(s.brdf, cfg, s.spec) for s in srcs]
    one = [fit_sets([t], [h], cfg, desc=f"one {j}") for j, (t, h) in enumerate(sets)]
    t_one = sum(r.seconds for r in one)
    batch = fit_sets([t for t, _ in sets], [h for _, h in sets], cfg, desc="batch")
    doc = {
        "k": len(sets),
        "epochs": epochs,
        "recipe": cfg.to_dict(),
        "one_at_a_time_seconds": round(t_one, 2),
        "batch_seconds": round(batch.seconds, 2),
        "one_at_a_time_per_minute": 60 * len(sets) / t_one,
        "batch_per_minute": 60 * len(sets) / batch.seconds,
        "speedup": t_one / batch.seconds,
        "pairs_one": [len(t) for t, _ in sets],
        "pairs_batch": min(len(t) for t, _ in sets),
        "heldout_one": [r.heldout_loss[0] for r in one],
        "heldout_batch": batch.heldout_loss,
    }
    print(json.dumps({k: v for k, v in doc.items() if k != "recipe"}, indent=1))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=1))
    return doc
