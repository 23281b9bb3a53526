"""Robust summaries of repeated timings (``benchmarks.gl_costs``, ``training.lod.costs``).

A measurement is a list of per-round values (each round: every candidate once, in a shuffled
order, so slow drifts of the shared machine's load hit every candidate alike). Its summary:
the median, the quartiles and a 95 % percentile-bootstrap confidence interval of the median
(2000 resamples, fixed seed). ``training.lod.selector`` treats two candidates whose intervals
overlap as not distinguishable and orders them statically.
"""

from __future__ import annotations

import numpy as np

BOOTSTRAP = 2000


def summarize(values, seed: int = 0, digits: int = 4) -> dict:
    """{median, q25, q75, ci95: [lo, hi], n} of ``values`` (rounded to ``digits``)."""
    a = np.asarray(values, dtype=np.float64)
    a = a[np.isfinite(a)]
    if a.size == 0:
        return {"median": None, "q25": None, "q75": None, "ci95": None, "n": 0}
    q25, med, q75 = np.percentile(a, [25, 50, 75])
    rng = np.random.default_rng(seed)
    boot = np.median(a[rng.integers(0, a.size, (BOOTSTRAP, a.size))], axis=1)
    lo, hi = np.percentile(boot, [2.5, 97.5])
    r = lambda v: round(float(v), digits)  # noqa: E731
    return {"median": r(med), "q25": r(q25), "q75": r(q75), "ci95": [r(lo), r(hi)], "n": a.size}


def load_average() -> list[float] | None:
    """The 1, 5 and 15 minute load averages (None where the OS has none)."""
    import os

    try:
        return [round(x, 2) for x in os.getloadavg()]
    except (AttributeError, OSError):
        return None
