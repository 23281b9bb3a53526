"""Training sets: sampled direction pairs, their network inputs and precomputed targets.

Targets are stored as ``log(1 + f_r cos theta_i)`` (the left term of the paper's Eq. 1), so the
loss of a batch is one subtraction away. Everything is one contiguous float32 tensor per field.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import torch
from torch import Tensor

from training.brdf import BRDF
from training.conventions import directions_to_angles, directions_to_network_input
from training.fit.sampling import Sampling, sample_directions
from training.loss import eq1_target


@dataclass
class TrainingSet:
    x: Tensor
    """(N, 6) float32 network input (hd6, or hd6-aniso)"""
    cos_i: Tensor
    """(N, 1) float32 cos(theta_i) = wi.z > 0"""
    target: Tensor
    """(N, 3) float32 log(1 + f_true cos theta_i)"""
    wi: np.ndarray
    """(N, 3) float64 directions towards the light"""
    wo: np.ndarray
    """(N, 3) float64 directions towards the viewer"""

    def __len__(self) -> int:
        return self.x.shape[0]

    def subset(self, n: int, seed: int) -> TrainingSet:
        """A seeded random subset of min(n, len) pairs, drawn without replacement (the
        baseline fits work on one)."""
        idx = np.random.default_rng(seed).choice(len(self), size=min(n, len(self)), replace=False)
        return TrainingSet(
            self.x[idx], self.cos_i[idx], self.target[idx], self.wi[idx], self.wo[idx]
        )

    def to(self, device: str) -> TrainingSet:
        return TrainingSet(
            self.x.to(device), self.cos_i.to(device), self.target.to(device), self.wi, self.wo
        )


def evaluate_source(brdf: BRDF, wi: np.ndarray, wo: np.ndarray, chunk: int = 1 << 18):
    """(N, 3) f_r of ``brdf`` and (N,) validity. Tabulated sources (MERL) mark unmeasured
    bins invalid; every other source is valid wherever it is finite."""
    f = np.empty((len(wi), 3))
    ok = np.ones(len(wi), dtype=bool)
    lookup = getattr(brdf, "lookup_interp", None)
    for s in range(0, len(wi), chunk):
        a, b = wi[s : s + chunk], wo[s : s + chunk]
        if lookup is not None:
            th, _, td, pd = directions_to_angles(a, b)
            f[s : s + chunk], ok[s : s + chunk] = lookup(th, td, pd)
        else:
            f[s : s + chunk] = np.asarray(brdf.fr(a, b), dtype=np.float64)
    return f, ok


def build_training_set(
    brdf: BRDF,
    n: int,
    sampling: Sampling = "rusinkiewicz",
    seed: int = 0,
    anisotropic: bool = False,
    what: str = "source",
) -> TrainingSet:
    """Sample ``n`` pairs, evaluate ``brdf``; ValueError if values are NaN/negative/all zero."""
    wi, wo = sample_directions(n, sampling, seed, anisotropic)
    f, ok = evaluate_source(brdf, wi, wo)
    bad = ~np.isfinite(f).all(-1) & ok
    if bad.any():
        raise ValueError(f"{what}: {int(bad.sum())} of {n} sampled values are NaN or Inf")
    if (f[ok] < 0).any():
        raise ValueError(f"{what}: {int((f[ok] < 0).any(-1).sum())} sampled values are negative")
    if ok.sum() < max(16, n // 100):
        raise ValueError(f"{what}: only {int(ok.sum())} of {n} sampled directions hold valid data")
    wi, wo, f = wi[ok], wo[ok], f[ok]
    if not (f > 0).any():
        raise ValueError(f"{what}: the BRDF is zero at every sampled direction pair")
    x = directions_to_network_input(wi, wo, anisotropic)
    cos_i = wi[:, 2:3]
    target = eq1_target(f, cos_i)
    as32 = lambda a: torch.from_numpy(np.ascontiguousarray(a, dtype=np.float32))  # noqa: E731
    return TrainingSet(as32(x), as32(cos_i), as32(target), wi, wo)
