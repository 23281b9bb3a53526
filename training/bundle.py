"""The default bundle: what the app loads when no data has been fetched.

Folder ``training/default_bundle/`` (committed, at most 5 MB), rebuilt by ``nbrdf bundle``:

``manifest.json``
    command, seed, sha256 of every input file (released .h5 weights, split) and of every
    bundle file, library versions, parameter counts, metrics.
``autoencoder.pt``
    {'config': AEConfig dict, 'state_dict'} of ``training.autoencoder.NBRDFAutoencoder``.
``materials.json``
    per library material: name, database, split ('train' | 'test' | 'extra'), latent (32),
    tsne (2), pca (2), albedo_rgb (3, directional albedo at normal incidence of the *decoded*
    material, linear RGB).
``latent_stats.json``
    mean (32,) and covariance (32, 32) of the augmented training latents.
``split.json``
    the AE train/test split of the MERL materials.
``reference_renders.npz``
    decoded renders of 3 materials (32 x 32, linear) for the load/decode regression test.

Optional files added by the importance-sampling engineer: ``is_labels.json`` (loaded into
``Bundle.is_params``) and ``importance_sampling.pt`` (left to their loader hook, registered
with ``register_bundle_hook``).
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Callable
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np

from training.latent_stats import latent_precision, mahalanobis_distance
from training.paths import BUNDLE_DIR
from training.weights import NetworkWeights

REQUIRED_FILES = ("manifest.json", "autoencoder.pt", "materials.json", "split.json")
OOD_MAHALANOBIS = 9.0
"""default out-of-distribution threshold on the Mahalanobis distance to the training latents;
a bundle's ``latent_stats.json`` stores its own (``ood_mahalanobis``: the larger of the chi(32)
99.9% quantile and 1.1 x the largest distance of a training material)"""
DECODED_SOURCE = "decoded from its latent code by the default bundle's autoencoder"


def check_latents(latents: np.ndarray, latent_dim: int) -> np.ndarray:
    """(K, D) or (D,) latents -> (K, D) float32; ValueError for a wrong shape, NaN or Inf."""
    z = np.asarray(latents, dtype=np.float32)
    if z.ndim == 1:
        z = z[None]
    if z.ndim != 2 or z.shape[1] != latent_dim:
        raise ValueError(f"latents must have shape (K, {latent_dim}), got {z.shape}")
    if not np.all(np.isfinite(z)):
        raise ValueError("latents contain NaN or Inf")
    return z


class BundleError(ValueError):
    """A bundle folder that is missing files or whose files do not match the manifest."""


@dataclass
class BundleMaterial:
    name: str
    database: str
    """'merl' | 'rgl' | 'nielsen'"""
    split: str
    """'train' | 'test' | 'extra' (RGL/Nielsen, not in the AE split)"""
    latent: np.ndarray
    """(32,) float32"""
    tsne: tuple[float, float]
    pca: tuple[float, float]
    albedo_rgb: tuple[float, float, float]
    """directional albedo at normal incidence of the decoded material, linear RGB"""


_HOOKS: list[Callable[[Bundle, Path], None]] = []


def register_bundle_hook(hook: Callable[[Bundle, Path], None]) -> None:
    """Run ``hook(bundle, folder)`` at the end of every ``load_bundle`` (e.g. to load extra
    files such as the importance-sampling network)."""
    if hook not in _HOOKS:
        _HOOKS.append(hook)


@dataclass
class Bundle:
    materials: list[BundleMaterial]
    manifest: dict
    model: object = field(repr=False)
    """training.autoencoder.model.NBRDFAutoencoder (eval mode)"""
    split: dict = field(default_factory=dict)
    latent_mean: np.ndarray | None = field(default=None, repr=False)
    latent_cov: np.ndarray | None = field(default=None, repr=False)
    path: Path | None = None
    is_params: dict | None = None
    latent_dim: int = 32
    ood_threshold: float = OOD_MAHALANOBIS
    """Mahalanobis distance above which ``flags`` reports out_of_distribution"""
    refine: dict | None = None
    """``training.autoencoder.refine.RefineConfig`` of the bundle's latents (latent_stats.json
    ``refine``); None = plain encoder latents (bundles from before refinement)"""

    def __post_init__(self) -> None:
        self._by_name = {m.name: m for m in self.materials}
        # (the latent_cov it was computed from, its regularised pseudo-inverse): see mahalanobis
        self._precision: tuple[np.ndarray, np.ndarray] | None = None

    def names(self) -> list[str]:
        return [m.name for m in self.materials]

    def material(self, name: str) -> BundleMaterial:
        try:
            return self._by_name[name]
        except (KeyError, TypeError):
            raise KeyError(
                f"material {name!r} is not in the bundle at {self.path} "
                f"({len(self.materials)} materials)"
            ) from None

    def _latents(self, latents: np.ndarray) -> np.ndarray:
        return check_latents(latents, self.latent_dim)

    def decode(self, latents: np.ndarray) -> np.ndarray:
        """(K, 32) -> (K, 675) float32 flat NBRDF weights (documented order)."""
        import torch

        z = self._latents(latents)
        with torch.no_grad():
            return self.model.decode(torch.from_numpy(z)).numpy().astype(np.float32)

    def encode(self, flat: np.ndarray, refine: bool = True) -> np.ndarray:
        """(K, 675) flat weights -> (K, 32) float32 latents, made as the bundle's own: the
        encoder, then (``refine`` and the bundle has a refinement config) the latent
        refinement of ``training.autoencoder.refine`` (about 0.1 s per material on a CPU)."""
        from training.autoencoder.train import encode_numpy

        x = np.asarray(flat, dtype=np.float32)
        if x.ndim == 1:
            x = x[None]
        n = self.model.n_params
        if x.ndim != 2 or x.shape[1] != n:
            raise ValueError(f"flat weights must have shape (K, {n}), got {x.shape}")
        if not np.all(np.isfinite(x)):
            raise ValueError("flat weights contain NaN or Inf")
        z = encode_numpy(self.model, x).astype(np.float32)
        if refine and self.refine is not None and self.latent_mean is not None:
            from training.autoencoder.refine import RefineConfig, refine_latents

            cfg = RefineConfig.from_dict(self.refine)
            z = refine_latents(self.model, x, z, *self.latent_distribution(), cfg)
        return z

    def decode_weights(
        self, latent: np.ndarray, name: str = "", source: str = ""
    ) -> NetworkWeights:
        """One (32,) latent -> NetworkWeights (6-21-21-3, isotropic)."""
        flat = self.decode(np.asarray(latent).reshape(1, -1))[0]
        return NetworkWeights.from_flat(
            flat, (21, 21), name=name, source=source or DECODED_SOURCE, extra={"decoded": True}
        )

    def latent_distribution(self) -> tuple[np.ndarray, np.ndarray]:
        """Mean (32,) and covariance (32, 32) of the (augmented) training latents."""
        if self.latent_mean is None or self.latent_cov is None:
            raise BundleError(f"bundle at {self.path} has no latent_stats.json")
        return self.latent_mean.copy(), self.latent_cov.copy()

    def mahalanobis(self, latents: np.ndarray) -> np.ndarray:
        """(K, 32) -> (K,) Mahalanobis distance to the training distribution (the precision
        matrix is computed once per ``latent_cov``)."""
        mean, cov = self.latent_distribution()
        if self._precision is None or self._precision[0] is not self.latent_cov:
            self._precision = (self.latent_cov, latent_precision(cov))
        return mahalanobis_distance(self._latents(latents), mean, precision=self._precision[1])

    def flags(self, latents: np.ndarray, clamp: bool = False) -> list[dict]:
        """Per latent: {'out_of_distribution', 'mahalanobis', 'non_physical', 'nan',
        'negative', 'max_albedo', 'albedo_over_1', 'clamped'} and, with ``clamp=True``,
        'latent' (the clamped latent, a list) -- see ``clamp_latents``."""
        from training.energy import physical_check

        z = self._latents(latents)
        maha = self.mahalanobis(z)
        checks = physical_check(self.decode(z))
        clamped = clamp_latents(self, z) if clamp else None
        out = []
        for k, c in enumerate(checks):
            rec = {"out_of_distribution": bool(maha[k] > self.ood_threshold)}
            rec["mahalanobis"] = float(maha[k])
            rec.update(c)
            rec["clamped"] = False
            if clamped is not None:
                rec["clamped"] = bool(clamped[1][k])
                rec["latent"] = clamped[0][k].tolist()
            out.append(rec)
        return out


def clamp_latents(bundle: Bundle, latents: np.ndarray, steps: int = 12) -> tuple[np.ndarray, list]:
    """Make latents safe to decode: pull each one towards the training mean, first onto the
    Mahalanobis ball of radius ``bundle.ood_threshold``, then (bisection on the segment to the mean)
    until the decoded material is physical. Returns ((K, 32) latents, per-latent changed)."""
    from training.energy import physical_check

    z = bundle._latents(latents).astype(np.float64)
    mean, _ = bundle.latent_distribution()
    maha = bundle.mahalanobis(z)
    r = bundle.ood_threshold
    scale = np.where(maha > r, r / np.maximum(maha, 1e-12), 1.0)
    z1 = mean + (z - mean) * scale[:, None]
    bad = np.array([c["non_physical"] for c in physical_check(bundle.decode(z1))])
    changed = scale < 1
    idx = np.nonzero(bad)[0]
    if len(idx):
        lo, hi = np.zeros(len(idx)), np.ones(len(idx))  # fraction of the way from the mean
        for _ in range(steps):  # bisection, all bad latents at once; 0 (the mean) is physical
            mid = 0.5 * (lo + hi)
            cand = mean + (z1[idx] - mean) * mid[:, None]
            ko = np.array([c["non_physical"] for c in physical_check(bundle.decode(cand))])
            hi, lo = np.where(ko, mid, hi), np.where(ko, lo, mid)
        z1[idx] = mean + (z1[idx] - mean) * lo[:, None]
        changed[idx] = True
    return z1.astype(np.float32), [bool(c) for c in changed]


def sha256_file(path: Path) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for chunk in iter(lambda: f.read(1 << 20), b""):
            h.update(chunk)
    return h.hexdigest()


def _read_json(path: Path):
    try:
        return json.loads(path.read_text())
    except (OSError, json.JSONDecodeError, UnicodeDecodeError) as e:
        raise BundleError(f"bundle file {path} is unreadable: {e}") from e


def _parse_material(row: dict, latent_dim: int, path: Path) -> BundleMaterial:
    try:
        latent = np.asarray(row["latent"], dtype=np.float32)
        if latent.shape != (latent_dim,) or not np.all(np.isfinite(latent)):
            raise ValueError(f"latent must be {latent_dim} finite numbers")
        return BundleMaterial(
            name=str(row["name"]),
            database=str(row["database"]),
            split=str(row["split"]),
            latent=latent,
            tsne=(float(row["tsne"][0]), float(row["tsne"][1])),
            pca=(float(row["pca"][0]), float(row["pca"][1])),
            albedo_rgb=tuple(float(v) for v in row["albedo_rgb"][:3]),
        )
    except (KeyError, TypeError, ValueError, IndexError) as e:
        raise BundleError(f"{path}: bad material entry {row.get('name', '?')!r}: {e}") from e


def load_bundle(path: Path | None = None, verify: bool = True) -> Bundle:
    """Load a bundle folder (default ``BUNDLE_DIR``); ``BundleError`` naming the missing or
    corrupted file (sha256 mismatch with the manifest when ``verify``)."""
    from training.autoencoder.train import load_model

    folder = Path(path) if path is not None else BUNDLE_DIR
    if not folder.is_dir():
        raise BundleError(f"bundle folder {folder} does not exist (build it with `nbrdf bundle`)")
    missing = [f for f in REQUIRED_FILES if not (folder / f).is_file()]
    if missing:
        raise BundleError(f"bundle {folder} is missing {', '.join(missing)}")
    manifest = _read_json(folder / "manifest.json")
    if not isinstance(manifest, dict):
        raise BundleError(f"{folder / 'manifest.json'} must hold a JSON object")
    if verify:
        for fname, digest in manifest.get("files", {}).items():
            fpath = folder / fname
            if not fpath.is_file():
                raise BundleError(f"bundle {folder} is missing {fname} (listed in the manifest)")
            if sha256_file(fpath) != digest:
                raise BundleError(
                    f"bundle file {fpath} is corrupted: sha256 differs from the manifest"
                )
    try:
        model, cfg = load_model(folder / "autoencoder.pt")
    except ValueError as e:
        raise BundleError(str(e)) from e
    rows = _read_json(folder / "materials.json")
    rows = rows.get("materials", rows) if isinstance(rows, dict) else rows
    if not isinstance(rows, list):
        raise BundleError(f"{folder / 'materials.json'} must hold a list of materials")
    materials = [_parse_material(r, cfg.latent_dim, folder / "materials.json") for r in rows]
    mean = cov = refine = None
    ood = OOD_MAHALANOBIS
    if (folder / "latent_stats.json").is_file():
        stats = _read_json(folder / "latent_stats.json")
        mean = np.asarray(stats["mean"], dtype=np.float64)
        cov = np.asarray(stats["cov"], dtype=np.float64)
        if mean.shape != (cfg.latent_dim,) or cov.shape != (cfg.latent_dim,) * 2:
            raise BundleError(f"{folder / 'latent_stats.json'}: wrong shapes")
        ood = float(stats.get("ood_mahalanobis", OOD_MAHALANOBIS))
        refine = stats.get("refine")
    is_params = None
    if (folder / "is_labels.json").is_file():
        is_params = _read_json(folder / "is_labels.json")
    bundle = Bundle(
        materials=materials,
        manifest=manifest,
        model=model,
        split=_read_json(folder / "split.json"),
        latent_mean=mean,
        latent_cov=cov,
        path=folder,
        is_params=is_params,
        latent_dim=cfg.latent_dim,
        ood_threshold=ood,
        refine=refine,
    )
    for hook in _HOOKS:
        hook(bundle, folder)
    return bundle
