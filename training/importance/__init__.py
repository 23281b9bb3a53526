"""BRDF importance sampling for NBRDFs: exact samplers, fitted labels, a latent -> parameters
predictor, the JSON schema for renderers, a convergence benchmark and a Mitsuba 3 plugin.

Entry point for the server: ``sampling_parameters(name_or_latent, model)``.
"""

from __future__ import annotations

import functools
import json
from pathlib import Path
from typing import Any

import numpy as np

__all__ = ["sampling_parameters", "load_labels", "bundle_tag"]


@functools.lru_cache(maxsize=4)
def _labels_cached(path: str, mtime: float) -> dict:
    try:
        data = json.loads(Path(path).read_text())
    except (OSError, json.JSONDecodeError) as e:
        raise ValueError(f"cannot read sampling labels {path}: {e}") from e
    if not isinstance(data, dict):
        raise ValueError(f"sampling labels {path} must hold a JSON object")
    return data


def load_labels(path: Path | None = None) -> dict:
    """The fitted labels table {name: {'phong': {...}, 'ggx': {...}, ...}} (cached)."""
    from training.paths import BUNDLE_DIR

    path = Path(path) if path else BUNDLE_DIR / "is_labels.json"
    if not path.is_file():
        raise FileNotFoundError(f"no sampling labels at {path}; run `nbrdf is-labels`")
    return _labels_cached(str(path), path.stat().st_mtime)


@functools.lru_cache(maxsize=2)
def _predictor_cached(path: str, mtime: float):
    from training.importance.predictor import load_predictor

    return load_predictor(Path(path))


def _predictor(path: Path | None = None):
    from training.paths import BUNDLE_DIR

    path = Path(path) if path else BUNDLE_DIR / "importance_sampling.pt"
    if not path.is_file():
        raise FileNotFoundError(f"no importance-sampling predictor at {path}; run `nbrdf train-is`")
    return _predictor_cached(str(path), path.stat().st_mtime)


def bundle_tag(bundle: Any) -> str:
    """Short hash of a bundle's file list (the predictor stores the tag it was trained on)."""
    import hashlib

    files = json.dumps(bundle.manifest.get("files", {}), sort_keys=True)
    return hashlib.sha256(files.encode()).hexdigest()[:16]


def _bundle_predictor(bundle: Any):
    """The predictor next to ``bundle`` (its folder), else the default bundle's."""
    path = getattr(bundle, "path", None)
    if path is not None and (Path(path) / "importance_sampling.pt").is_file():
        return _predictor(Path(path) / "importance_sampling.pt")
    return _predictor()


def _predicted(bundle: Any, latent: np.ndarray, model: str) -> tuple[dict, dict]:
    pred = _bundle_predictor(bundle) if bundle is not None else _predictor()
    if latent.shape != (pred.latent_dim,):
        raise ValueError(f"latent must have {pred.latent_dim} values, got {latent.size}")
    if not np.all(np.isfinite(latent)):
        raise ValueError("latent contains NaN or Inf")
    flags: dict = {}
    if bundle is not None:
        f = bundle.flags(latent[None])[0]
        flags = {
            "out_of_distribution": bool(f["out_of_distribution"]),
            "mahalanobis": float(f["mahalanobis"]),
            "predictor_matches_bundle": pred.state.get("bundle") == bundle_tag(bundle),
        }
    return pred.predict(latent[None])[0][model], flags


def sampling_parameters(
    name_or_latent: str | Any,
    model: str = "phong",
    source: str = "auto",
    bundle: Any = None,
) -> dict:
    """Sampling parameters of a library material or a latent code, as a schema document
    (``training.importance.schema``: model, parameters, source, pdf formula, frame, ranges).

    name_or_latent: a library material name (str) or a latent vector (32,) of the bundle's
        autoencoder (list or array).
    model: 'phong' (Blinn-Phong + cosine, exponent/weight) or 'ggx' (GGX VNDF + cosine,
        alpha/weight).
    source: 'auto' (fitted label for a named material, else predicted from the latent),
        'fitted' (names only) or 'predicted' (the network on the latent).
    bundle: a loaded ``training.bundle.Bundle`` (default: ``load_bundle()`` when needed).
    Raises ValueError (bad model/source/latent), KeyError (unknown name), FileNotFoundError
    (labels or predictor not built)."""
    from training.importance.schema import make_document

    if model not in ("phong", "ggx"):
        raise ValueError(f"model must be 'phong' or 'ggx', got {model!r}")
    if source not in ("auto", "fitted", "predicted"):
        raise ValueError(f"source must be 'auto', 'fitted' or 'predicted', got {source!r}")
    if isinstance(name_or_latent, str):
        from training.library import validate_name

        name = validate_name(name_or_latent)
        if source in ("auto", "fitted"):
            own = Path(bundle.path) / "is_labels.json" if getattr(bundle, "path", None) else None
            labels = load_labels(own if own is not None and own.is_file() else None)
            if name in labels:
                return make_document(model, labels[name][model], "fitted", name)
            if source == "fitted":
                raise KeyError(f"material {name!r} has no fitted sampling label")
        if bundle is None:
            from training.bundle import load_bundle

            bundle = load_bundle()
        latent = np.asarray(bundle.material(name).latent, dtype=np.float32).reshape(-1)
        params, flags = _predicted(bundle, latent, model)
        return make_document(model, params, "predicted", name, flags)
    if source == "fitted":
        raise ValueError("source='fitted' needs a material name, not a latent")
    try:
        latent = np.asarray(name_or_latent, dtype=np.float32).reshape(-1)
    except (TypeError, ValueError) as e:
        raise ValueError(f"latent must be a list of numbers: {e}") from e
    if bundle is None:
        try:
            from training.bundle import load_bundle

            bundle = load_bundle()
        except (ValueError, FileNotFoundError):
            bundle = None
    params, flags = _predicted(bundle, latent, model)
    return make_document(model, params, "predicted", None, flags)
