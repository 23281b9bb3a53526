"""Do the RGL training sets depend on the process that builds them? (docs/results.md,
"Process-dependent RGL values").

Builds the default training sets (800,000 Rusinkiewicz pairs, seed 0) of the 5 RGL measurements
in ``--runs`` fresh processes, each after reading ``--preload`` (a JSON file, to give the process
another heap history, as ``bench-fit sizes`` had), and compares every run's targets with the
first run's: rows that differ, their share with phi_d < 0, and how many differ by more than 1e-3
and 1e-2 relative (in f cos theta_i). Prints one line per material and run; all zeros after
commit 46ae7a1. To see the old behaviour, run it with the adapter of 8025c52 (for example from a
git worktree of that commit using this ``.venv``). Under the heavy-job lock, about 2 minutes:

    flock /tmp/nbrdf-heavy.lock .venv/bin/python benchmarks/rgl_process_check.py
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np

_BUILD = """
import json, sys
from pathlib import Path
json.loads(Path(sys.argv[2]).read_text())
import numpy as np
from training.fit.config import FitConfig
from training.fit.run import sets_for
from training.fit.sources import open_source
refs = [open_source(str(p)) for p in sorted(Path("data/rgl-measured").glob("*.bsdf"))]
cfg = FitConfig(progress=False)
np.savez(sys.argv[1], **{r.name: sets_for(r.brdf, cfg, r.spec)[0].target.numpy() for r in refs})
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--runs", type=int, default=4)
    ap.add_argument("--preload", type=Path, default=Path("benchmarks/results/fit_sizes.json"))
    args = ap.parse_args()

    from training.conventions import directions_to_angles
    from training.fit.sampling import sample_directions

    wi, wo = sample_directions(800_000, "rusinkiewicz", 0, False)
    neg = directions_to_angles(wi, wo)[3] < 0
    with tempfile.TemporaryDirectory() as tmp:
        paths = [Path(tmp) / f"run{k}.npz" for k in range(args.runs)]
        for p in paths:
            subprocess.run([sys.executable, "-c", _BUILD, str(p), str(args.preload)], check=True)
        runs = [dict(np.load(p)) for p in paths]
    for name, first in runs[0].items():
        for k, run in enumerate(runs[1:], 1):
            a, b = np.expm1(first.astype(np.float64)), np.expm1(run[name].astype(np.float64))
            rows = (a != b).any(1)
            rel = np.abs(a - b).max(1) / np.maximum(np.maximum(a, b).max(1), 1e-12)
            share = float(neg[rows].mean()) if rows.any() and len(a) == len(neg) else float("nan")
            print(
                f"{name:24s} run {k} vs 0: {int(rows.sum()):7d} rows differ "
                f"({rows.mean():.1%}; with phi_d < 0: {share:.0%}), "
                f"{int((rel > 1e-3).sum())} by > 1e-3, {int((rel > 1e-2).sum())} by > 1 %, "
                f"max {rel.max():.3g}"
            )


if __name__ == "__main__":
    main()
