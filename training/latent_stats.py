"""Distances in the latent space: the regularised precision of the training latents'
covariance and the Mahalanobis distance (the out-of-distribution flag of ``training.bundle``,
the trust region of ``training.autoencoder.refine``)."""

from __future__ import annotations

import numpy as np


def latent_precision(cov: np.ndarray) -> np.ndarray:
    """Pseudo-inverse of the covariance regularised by 1e-6 of its mean variance."""
    cov = np.asarray(cov, np.float64)
    return np.linalg.pinv(cov + 1e-6 * np.eye(len(cov)) * np.trace(cov) / len(cov))


def mahalanobis_distance(
    latents: np.ndarray,
    mean: np.ndarray,
    cov: np.ndarray | None = None,
    precision: np.ndarray | None = None,
) -> np.ndarray:
    """(K, d) -> (K,) Mahalanobis distance, covariance regularised by 1e-6 of its mean
    variance (the same as ``training.autoencoder.refine.whitening``); ``precision``:
    ``latent_precision(cov)`` already computed (then ``cov`` is not needed)."""
    prec = latent_precision(cov) if precision is None else precision
    d = np.asarray(latents, np.float64) - np.asarray(mean, np.float64)
    return np.sqrt(np.maximum(np.einsum("ki,ij,kj->k", d, prec, d), 0.0))
