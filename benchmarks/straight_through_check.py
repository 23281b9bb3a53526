"""Ground-truth fits of small networks with and without ``FitConfig.straight_through``.

The recommended recipe of then (``OLD_DEFAULT``) on two diffuse RGL measurements, (w, w)
networks, mean protocol SSIM at 128 px and the fraction of held-out pairs at which each output
channel is exactly zero (a dead channel: 1.0). Run under the heavy-job lock, about 1 minute per
width:

    flock /tmp/nbrdf-heavy.lock .venv/bin/python benchmarks/straight_through_check.py 4 8
"""

from __future__ import annotations

import dataclasses
import sys

import torch

from training.evaluate import ProtocolConfig, evaluate, render_views
from training.fit.config import FitConfig
from training.fit.run import sets_for
from training.fit.sources import open_source
from training.fit.train import fit_sets
from training.model import batched_forward

# the default recipe of FitConfig when this check ran (it changed since: docs/benchmarks.md)
OLD_DEFAULT = dict(
    batch_size=1024, lr=2e-3, max_epochs=20, patience=4, init="torch", adam_beta2=0.999
)
PATHS = ("data/rgl-measured/paper_white_rgb.bsdf", "data/rgl-measured/acrylic_felt_green_rgb.bsdf")


def main(widths: list[int]) -> None:
    torch.set_num_threads(1)
    refs = [open_source(p) for p in PATHS]
    proto = ProtocolConfig(size=128)
    base = FitConfig(progress=False, threads=1, **OLD_DEFAULT)
    sets = [sets_for(r.brdf, base, r.spec) for r in refs]
    views = [render_views(r.brdf, proto) for r in refs]
    hx = torch.stack([s[1].x for s in sets])
    for w in widths:
        for st in (False, True):
            cfg = dataclasses.replace(base, hidden=(w, w), straight_through=st)
            res = fit_sets([s[0] for s in sets], [s[1] for s in sets], cfg)
            with torch.no_grad():
                zero = (batched_forward(res.flat, hx, (w, w)) == 0).float().mean(1)
            for j, r in enumerate(refs):
                ssim = evaluate(res.model(j).to_weights(), r.brdf, proto, views[j])["summary"]
                print(
                    f"{w}x{w} straight_through={st!s:5} {r.name:24s} SSIM {ssim['ssim']:.4f} "
                    f"eq1 {res.heldout_eq1[j]:.4f} zero per channel {zero[j].numpy().round(2)}",
                    flush=True,
                )


if __name__ == "__main__":
    main([int(a) for a in sys.argv[1:]] or [4, 8])
