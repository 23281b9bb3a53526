"""Torch CPU cost of every LOD candidate: f_r evaluations per second (float32, 1 thread),
written to ``training/default_lod/lod_costs.json`` by ``nbrdf bench --run``.

Noise is separated from cost by interleaving: per round, every candidate (the analytic fits,
the isotropic and the ``hd6-aniso`` networks) in a shuffled order evaluates one batch of
direction pairs ``calls`` times (about 50 ms, at least 3 calls); a round's value is the median
call. Over ``rounds`` rounds: median, quartiles and a 95 % bootstrap interval of the median
(``training.lod.timing``). Batches of 65536 pairs (one 256 x 256 frame, the unit of the GL
costs: the selector's basis) and of 1e6 (the batch of the earlier, best-of-3 measurement)."""

from __future__ import annotations

import json
import platform
import statistics
import time
from pathlib import Path

BATCHES = (65536, 1_000_000)
BASIS_BATCH = 65536


def _fns(seed: int = 0) -> dict:
    import torch

    from training.baselines import BASELINES
    from training.lod.candidates import every_candidate
    from training.render import nbrdf_fr

    gen = torch.Generator().manual_seed(seed)
    out = {}
    for name, c in every_candidate().items():
        if c.kind == "nbrdf":
            flat = torch.randn(1, c.n_params, generator=gen) * 0.3
            out[name] = nbrdf_fr(flat, c.hidden, c.anisotropic)
        else:
            model = BASELINES[name]
            raw = model.raw_init(model.starts()[0])
            out[name] = lambda a, b, model=model, raw=raw: model.fr(a, b, raw)  # noqa: E731
    return out


def measure(
    batches=BATCHES, rounds: int = 15, target_s: float = 0.05, min_calls: int = 3, seed: int = 0
) -> dict:
    """batch -> name -> {evals_per_s: summary, seconds_per_million: median, calls_per_round}."""
    import numpy as np
    import torch

    from training.fit.sampling import sample_directions
    from training.lod.timing import summarize

    torch.set_num_threads(1)  # see TableConfig.threads: 2 threads stall on the shared machine
    fns = _fns(seed)
    order_rng = np.random.default_rng(seed + 1)
    out = {}
    with torch.no_grad():
        for b in batches:
            wi, wo = (torch.from_numpy(a).float() for a in sample_directions(b, seed=5))
            calls = {}
            for name, fr in fns.items():  # warm-up and calls per round
                fr(wi, wo)
                t0 = time.perf_counter()
                fr(wi, wo)
                calls[name] = max(min_calls, int(np.ceil(target_s / (time.perf_counter() - t0))))
            per = {n: [] for n in fns}
            names = list(fns)
            for _ in range(rounds):
                for i in order_rng.permutation(len(names)):
                    n = names[i]
                    ts = []
                    for _ in range(calls[n]):
                        t0 = time.perf_counter()
                        fns[n](wi, wo)
                        ts.append(time.perf_counter() - t0)
                    per[n].append(statistics.median(ts))
            out[str(b)] = {
                n: {
                    "evals_per_s": summarize([b / t for t in v], digits=0),
                    "seconds_per_million": round(statistics.median(v) * 1e6 / b, 5),
                    "calls_per_round": calls[n],
                }
                for n, v in per.items()
            }
    return out


def measure_torch(path: Path, command: str, rounds: int = 15) -> dict:
    from training.formats.errors import atomic_write_text
    from training.lod.timing import load_average

    load0, t0 = load_average(), time.perf_counter()
    by_batch = measure(rounds=rounds)
    basis = by_batch[str(BASIS_BATCH)]
    doc = {
        "version": 2,
        "command": command,
        "what": (
            "torch CPU f_r evaluations per second, float32, 1 thread; per batch size, "
            f"{rounds} interleaved rounds (shuffled candidate order, median call of each), "
            "median and 95 % bootstrap CI over rounds; top-level candidates: batch "
            f"{BASIS_BATCH}"
        ),
        "rounds": rounds,
        "basis_batch": BASIS_BATCH,
        "batches": by_batch,
        # version-1 layout: evals_per_s as a number, at the basis batch
        "candidates": {
            n: {
                "evals_per_s": v["evals_per_s"]["median"],
                "evals_per_s_ci95": v["evals_per_s"]["ci95"],
                "seconds_per_million": v["seconds_per_million"],
            }
            for n, v in basis.items()
        },
        "wall_s": round(time.perf_counter() - t0, 1),
        "load_average_start": load0,
        "load_average_end": load_average(),
        "machine": {"python": platform.python_version(), "cpu": platform.processor()},
        "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
    }
    path.parent.mkdir(parents=True, exist_ok=True)
    atomic_write_text(path, json.dumps(doc, indent=1) + "\n")
    return doc
