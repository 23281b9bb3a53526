"""Per-sample cost of each sampling method, interleaved (robust to a busy machine).

    .venv/bin/python benchmarks/is_cost.py            # -> benchmarks/results/is_cost.json

Renders the sphere-env scene (32 px) for 5 test materials at 16 spp with every method, in
round-robin order, 7 rounds; reports the median seconds and the ratio to cosine.
"""

from __future__ import annotations

import json
import statistics
import time
from pathlib import Path

import numpy as np
import torch

from training.autoencoder.data import load_split
from training.importance import load_labels
from training.importance.convergence import render_progressive
from training.importance.convergence_run import METHODS, make_method
from training.importance.scenes import make_scene
from training.library import Library


def main() -> None:
    torch.set_num_threads(2)
    names = load_split()["test"][:5]
    labels = load_labels()
    flat = torch.from_numpy(np.stack([Library().load(n).flat() for n in names]))
    fitted = [labels[n] for n in names]
    scene = make_scene("sphere-env", 32)
    samplers = {m: make_method(m.replace("predicted", "fitted"), fitted, None) for m in METHODS}
    times: dict[str, list[float]] = {m: [] for m in METHODS}
    for r in range(7):
        for m, s in samplers.items():
            t0 = time.perf_counter()
            render_progressive(scene, flat, s, [16], seed=r)
            times[m].append(time.perf_counter() - t0)
    med = {m: statistics.median(v) for m, v in times.items()}
    doc = {
        "command": "python benchmarks/is_cost.py",
        "note": "predicted methods timed with fitted parameters (same sampler code)",
        "median_seconds": med,
        "ratio_to_cosine": {m: med[m] / med["cosine"] for m in med},
        "materials": names,
    }
    out = Path("benchmarks/results/is_cost.json")
    out.write_text(json.dumps(doc, indent=1) + "\n")
    print(json.dumps(doc["ratio_to_cosine"]))


if __name__ == "__main__":
    main()
