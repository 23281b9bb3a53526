"""The float64 pair subset the tabulated baselines (Dupuy, NPF) fit on."""

from __future__ import annotations

import numpy as np

from training.fit.dataset import TrainingSet


def pair_subset(
    train: TrainingSet, n: int, seed: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(wi (M, 3), wo (M, 3), cos theta_i (M,), target log(1 + f cos) (M, 3)), float64, of a
    seeded subset of M = min(n, len(train)) pairs; ValueError for fewer than 16 pairs."""
    if len(train) < 16:
        raise ValueError(f"the training set has {len(train)} pairs, need at least 16")
    sub = train.subset(n, seed)
    cos = np.asarray(sub.cos_i, dtype=np.float64)[:, 0]
    return sub.wi, sub.wo, cos, np.asarray(sub.target, dtype=np.float64)
