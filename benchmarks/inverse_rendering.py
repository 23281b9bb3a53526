"""Inverse rendering in Mitsuba 3: recover a material's latent through the decoder and the
``nbrdf`` plugin (``training.importance.mitsuba_inverse``); writes the convergence curve.

    .venv/bin/python -m benchmarks inverse-rendering [--steps 40] [--target T] [--start S]
    # -> benchmarks/results/inverse_rendering.json and .png
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

from training.importance.mitsuba_inverse import InverseConfig, recover_latent

RESULTS = Path(__file__).parent / "results"


def main(argv: list[str] | None = None) -> int:
    d = InverseConfig()
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--target", default=d.target)
    ap.add_argument("--start", default=d.start)
    ap.add_argument("--steps", type=int, default=d.steps)
    ap.add_argument("--lr", type=float, default=d.lr)
    ap.add_argument("--out", type=Path, default=RESULTS / "inverse_rendering.json")
    args = ap.parse_args(argv)
    cfg = InverseConfig(target=args.target, start=args.start, steps=args.steps, lr=args.lr)
    run = recover_latent(cfg, log=print)
    doc = {"command": " ".join(["python -m benchmarks inverse-rendering", *(argv or [])])}
    doc.update(run.to_json())
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1) + "\n")

    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import numpy as np

    fig, (ax, a1, a2) = plt.subplots(1, 3, figsize=(10, 3.2), width_ratios=(2, 1, 1))
    ax.plot(run.errors, marker=".")
    ax.set_xlabel("Adam step")
    ax.set_ylabel("relative RMSE to the target image")
    ax.set_title(f"{cfg.start} -> {cfg.target}")
    ax.grid(alpha=0.3)
    for a, img, title in ((a1, run.image, "reached"), (a2, run.target_image, "target")):
        a.imshow(np.clip(img / (1 + img), 0, 1) ** (1 / 2.2))
        a.set_title(title)
        a.axis("off")
    fig.tight_layout()
    fig.savefig(args.out.with_suffix(".png"), dpi=110)
    print(f"wrote {args.out} and {args.out.with_suffix('.png')}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
