"""Torch CPU cost of every LOD candidate: f_r evaluations per second (float32, 1 thread, best
of 3 passes over 1e6 direction pairs; ``training.fit.bench_sizes.eval_cost``), written to
``benchmarks/results/lod_costs.json`` by ``nbrdf bench --run``."""

from __future__ import annotations

import json
import platform
import time
from pathlib import Path


def measure(n: int = 1_000_000, repeats: int = 3, seed: int = 0) -> dict:
    """name -> {evals_per_s, seconds_per_million} for every candidate."""
    import torch

    from training.baselines import BASELINES
    from training.fit.bench_sizes import eval_cost
    from training.lod.candidates import all_candidates
    from training.render import nbrdf_fr

    torch.set_num_threads(1)  # see TableConfig.threads: 2 threads stall on the shared machine
    gen = torch.Generator().manual_seed(seed)
    out = {}
    for name, c in all_candidates().items():
        if c.kind == "nbrdf":
            flat = torch.randn(1, c.n_params, generator=gen) * 0.3
            fr = nbrdf_fr(flat, c.hidden)
        else:
            model = BASELINES[name]
            raw = model.raw_init(model.starts()[0])
            fr = lambda a, b, model=model, raw=raw: model.fr(a, b, raw)  # noqa: E731
        spm = eval_cost(fr, n, repeats)
        out[name] = {"seconds_per_million": round(spm, 5), "evals_per_s": round(1e6 / spm)}
    return out


def measure_torch(path: Path, command: str) -> dict:
    from training.formats.errors import atomic_write_text

    doc = {
        "command": command,
        "what": "torch CPU f_r evaluations per second, float32, 1 thread, batch of 1e6 pairs",
        "candidates": measure(),
        "machine": {"python": platform.python_version(), "cpu": platform.processor()},
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(doc, indent=1) + "\n")
    return doc
