"""2-D maps of all materials (t-SNE and PCA coordinates from the bundle).

Materials outside the bundle's fitted embedding (user-saved, or released ones the bundle lacks)
are placed from their latent: PCA by the affine map least-squares fitted from the bundle's
latents to its PCA coordinates (exact when the bundle's PCA is a linear projection); t-SNE by
the mean position of the 5 nearest bundle materials in latent space. Those points are flagged
``approximate``. The map of built-in materials is computed once and cached.
"""

from __future__ import annotations

import threading

import numpy as np

from server.services.catalog import Catalog
from server.services.errors import Invalid, quoted

K_NEIGHBOURS = 5


class EmbeddingService:
    def __init__(self, catalog: Catalog):
        self.catalog = catalog
        self._fit: dict | None = None
        self._lock = threading.Lock()

    def _fitted(self) -> dict:
        with self._lock:
            if self._fit is None:
                b = self.catalog.require_bundle()
                lat = np.stack([np.asarray(m.latent, np.float64) for m in b.materials])
                pca = np.array([m.pca for m in b.materials], np.float64)
                tsne = np.array([m.tsne for m in b.materials], np.float64)
                design = np.hstack([lat, np.ones((len(lat), 1))])
                affine, *_ = np.linalg.lstsq(design, pca, rcond=None)  # (dim + 1, 2)
                self._fit = {"latents": lat, "tsne": tsne, "affine": affine}
            return self._fit

    def place(self, latent: np.ndarray, method: str) -> tuple[float, float]:
        fit = self._fitted()
        z = np.asarray(latent, np.float64)
        if method == "pca":
            x, y = np.append(z, 1.0) @ fit["affine"]
            return float(x), float(y)
        d = np.linalg.norm(fit["latents"] - z[None], axis=1)
        near = np.argsort(d)[:K_NEIGHBOURS]
        x, y = fit["tsne"][near].mean(0)
        return float(x), float(y)

    def points(self, method: str) -> list[dict]:
        if method not in ("tsne", "pca"):
            raise Invalid(f"unknown embedding method {quoted(method)} (tsne or pca)")
        self.catalog.require_bundle()
        out = []
        for e in self.catalog.entries():
            xy = e.tsne if method == "tsne" else e.pca
            approx = xy is None
            if approx:
                try:
                    xy = self.place(self.catalog.latent(e.name), method)
                except Exception:  # a saved material whose weights cannot be encoded
                    continue
            out.append(
                {"name": e.name, "database": e.database, "x": float(xy[0]), "y": float(xy[1]),
                 "approximate": approx}
            )  # fmt: skip
        return out
