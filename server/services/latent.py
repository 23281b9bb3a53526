"""Latent-space operations over the bundle: decode, interpolate, generate.

Generation samples the Gaussian fitted to the training latents (``Bundle.latent_distribution``):
z = mean + spread * L e with L L^T = covariance, e ~ N(0, I) (spread 1 by default); ``near``
centres it on one material's latent (spread 0.25 by default). Every latent is flagged by
``Bundle.flags`` (out of distribution by Mahalanobis distance, non-physical, clamped).
"""

from __future__ import annotations

import numpy as np

from server.services.catalog import Catalog
from server.services.errors import Invalid
from training.weights import NetworkWeights


def check_latent(bundle, latent) -> np.ndarray:
    """list / array -> (latent_dim,) float32; Invalid if the length is wrong or not finite."""
    z = np.asarray(latent, dtype=np.float64).ravel()
    dim = int(bundle.latent_dim)
    if z.size != dim:
        raise Invalid(f"latent has {z.size} values, expected {dim}")
    if not np.all(np.isfinite(z)):
        raise Invalid("latent contains NaN or Inf")
    if np.any(np.abs(z) > 3.0e38):
        raise Invalid("latent values overflow float32")
    return z.astype(np.float32)


def _plain(flags: dict) -> dict:
    """numpy scalars -> JSON-ready Python values."""
    out = {}
    for k, v in flags.items():
        if isinstance(v, np.generic):
            v = v.item()
        if isinstance(v, float) and not np.isfinite(v):
            v = None
        out[k] = v
    return out


class LatentService:
    def __init__(self, catalog: Catalog):
        self.catalog = catalog

    @property
    def bundle(self):
        return self.catalog.require_bundle()

    def flags(self, latents: np.ndarray, physical: bool = True) -> list[dict]:
        """``Bundle.flags`` per latent; ``physical=False`` skips the energy check
        (``non_physical`` is then None) and keeps the Mahalanobis out-of-distribution test."""
        if physical:
            return [_plain(f) for f in self.bundle.flags(latents)]
        maha = np.asarray(self.bundle.mahalanobis(latents), dtype=np.float64)
        limit = float(getattr(self.bundle, "ood_threshold", np.inf))
        return [
            {"out_of_distribution": bool(m > limit), "mahalanobis": float(m),
             "non_physical": None, "clamped": False, "physical_check": "skipped"}
            for m in maha
        ]  # fmt: skip

    def decode(self, latents: np.ndarray, names: list[str] | None = None) -> list[NetworkWeights]:
        """(K, latent_dim) -> K NetworkWeights (decoder output, documented flat order)."""
        try:
            flat = np.asarray(self.bundle.decode(np.asarray(latents, dtype=np.float32)))
        except ValueError as e:  # e.g. an interpolated latent that overflowed float32
            raise Invalid(f"cannot decode: {e}") from None
        names = names or [""] * len(flat)
        return [
            NetworkWeights.from_flat(f, name=n, source="decoded from a latent (autoencoder)")
            for f, n in zip(flat, names)
        ]

    def resolve(self, ref: str | list[float]) -> np.ndarray:
        """A material name or a latent -> (latent_dim,) latent."""
        if isinstance(ref, str):
            return check_latent(self.bundle, self.catalog.latent(ref))
        return check_latent(self.bundle, ref)

    def resolve_weights(self, ref: str | list[float]) -> NetworkWeights:
        if isinstance(ref, str):
            return self.catalog.weights(ref)
        return self.decode(self.resolve(ref)[None])[0]

    def interpolate(self, a, b, ts: list[float], space: str) -> dict:
        if space == "latent":
            za, zb = self.resolve(a), self.resolve(b)
            t = np.asarray(ts, dtype=np.float32)[:, None]
            z = (1 - t) * za[None] + t * zb[None]  # (T, latent_dim)
            weights = self.decode(z)
            return {"latents": z.tolist(), "weights": weights, "flags": self.flags(z)}
        wa, wb = self.resolve_weights(a), self.resolve_weights(b)
        if wa.hidden != wb.hidden or wa.anisotropic != wb.anisotropic:
            raise Invalid(
                f"cannot interpolate weights of different architectures: hidden {wa.hidden} "
                f"vs {wb.hidden}"
            )
        fa, fb = wa.flat(), wb.flat()
        weights = [
            NetworkWeights.from_flat(
                (1 - t) * fa + t * fb,
                hidden=wa.hidden,
                anisotropic=wa.anisotropic,
                source=f"weight-space interpolation t={t:g}",
            )
            for t in ts
        ]
        return {"latents": None, "weights": weights, "flags": None}

    def generate(self, n: int, seed: int, near: str | None, spread: float | None) -> dict:
        mean, cov = self.bundle.latent_distribution()
        mean = np.asarray(mean, dtype=np.float64)
        cov = np.asarray(cov, dtype=np.float64)
        # eigen-decomposition tolerates a singular covariance (fewer materials than dims)
        vals, vecs = np.linalg.eigh((cov + cov.T) / 2)
        root = vecs * np.sqrt(np.clip(vals, 0, None))[None]  # root @ root.T = cov
        if near is not None:
            centre, s, what = self.resolve(near).astype(np.float64), spread or 0.25, f"near {near}"
        else:
            centre, s, what = mean, spread or 1.0, "library"
        rng = np.random.default_rng(seed)
        e = rng.standard_normal((n, mean.size))
        z = (centre[None] + s * e @ root.T).astype(np.float32)  # (n, latent_dim)
        weights = self.decode(z)
        return {
            "distribution": f"gaussian fitted to the training latents ({what}, spread {s:g})",
            "latents": z.tolist(),
            "weights": weights,
            "flags": self.flags(z),
        }
