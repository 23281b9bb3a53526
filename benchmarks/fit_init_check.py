"""Does the weight init change where the recommended optimiser recipe ends? Held-out Eq. 1 of
the speed benchmark's recipe (``nbrdf bench-fit speed``'s "ours": Eq. 1 alone, Rusinkiewicz
sampling, one-cycle Adam lr 2e-3, batch 1024, 20 epochs) with the default 'torch' init and with
'glorot' (Keras's, the paper's), on the same training and held-out sets, one seed.

Usage: python benchmarks/fit_init_check.py MATERIAL.bsdf ... [--threads 1]
Writes benchmarks/results/fit_init_check.json (curves: seconds, held-out Eq. 1 per epoch).
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

RESULTS = Path(__file__).resolve().parents[1] / "benchmarks" / "results"
# the default recipe of FitConfig when this check ran (it changed since: docs/benchmarks.md)
OLD_DEFAULT = dict(
    batch_size=1024, lr=2e-3, max_epochs=20, patience=4, init="torch", adam_beta2=0.999
)


def main() -> None:
    import torch

    from training.fit.config import FitConfig
    from training.fit.run import sets_for
    from training.fit.sources import open_source
    from training.fit.train import fit_sets

    ap = argparse.ArgumentParser()
    ap.add_argument("materials", nargs="+")
    ap.add_argument("--threads", type=int, default=1)
    ap.add_argument("--seed", type=int, default=0)
    args = ap.parse_args()
    torch.set_num_threads(args.threads)
    doc = {"command": "python benchmarks/fit_init_check.py " + " ".join(args.materials)}
    doc["materials"] = {}
    for spec in args.materials:
        src = open_source(spec)
        base = dict(
            OLD_DEFAULT,
            seed=args.seed,
            sampling="rusinkiewicz",
            haze_eps=None,
            progress=False,
            threads=args.threads,
        )
        train, held = sets_for(src.brdf, FitConfig(**base), src.spec)
        row = {}
        for init in ("torch", "glorot"):
            cfg = FitConfig(**{**base, "init": init})
            r = fit_sets([train], [held], cfg, desc=f"{src.name} {init}")
            row[init] = {
                "heldout_eq1": r.heldout_eq1[0],
                "seconds": round(r.seconds, 1),
                "epochs": r.epochs,
                "curve": [(h["seconds"], h["heldout_eq1"][0]) for h in r.history],
            }
            print(f"{src.name} {init}: held-out Eq. 1 {r.heldout_eq1[0]:.5f} in {r.seconds:.1f} s")
        doc["materials"][src.name] = row
    out = RESULTS / "fit_init_check.json"
    out.write_text(json.dumps(doc, indent=1) + "\n")
    print(f"wrote {out}")


if __name__ == "__main__":
    main()
