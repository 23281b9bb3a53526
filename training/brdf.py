"""The one interface every BRDF source offers: ``fr(wi, wo) -> rgb``.

NBRDF networks, MERL tables, RGL measurements and analytic models all implement ``BRDF``, so
fitting, evaluation and rendering never care which one they hold.

Conventions (``training.conventions``): wi, wo (N, 3) unit vectors in the local shading frame
(n = +z), both pointing away from the surface, wi towards the light; returns (N, 3) linear RGB
f_r per steradian *without* the cosine, 0 where wi.z <= 0 or wo.z <= 0.
"""

from __future__ import annotations

from typing import Protocol, runtime_checkable

import numpy as np


@runtime_checkable
class BRDF(Protocol):
    name: str
    anisotropic: bool

    def fr(self, wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
        """(N, 3), (N, 3) -> (N, 3) linear RGB f_r, no cosine."""
        ...


def check_directions(wi: np.ndarray, wo: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Validate shapes (N, 3) and finiteness; returns float64 arrays."""
    wi = np.asarray(wi, dtype=np.float64)
    wo = np.asarray(wo, dtype=np.float64)
    if wi.shape != wo.shape or wi.ndim != 2 or wi.shape[1] != 3:
        raise ValueError(f"wi and wo must both have shape (N, 3), got {wi.shape} and {wo.shape}")
    if not (np.all(np.isfinite(wi)) and np.all(np.isfinite(wo))):
        raise ValueError("wi/wo contain NaN or Inf")
    return wi, wo


def upper_hemisphere(wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
    """(N,) bool: both directions strictly above the surface."""
    return (wi[..., 2] > 0) & (wo[..., 2] > 0)
