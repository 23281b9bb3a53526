"""Importance-sampling parameters (the ``training.importance.schema`` document) from
``training.importance.sampling_parameters``: fitted labels for library materials, the
latent -> parameters predictor otherwise. Missing labels / predictor files answer 503."""

from __future__ import annotations

from typing import Any

import numpy as np

from server.services.errors import Invalid, NotFound, Unavailable, quoted

MODELS = ("phong", "ggx")
UNAVAILABLE = "importance sampling is not available"


class ImportanceService:
    def __init__(self, bundle: Any | None):
        self.bundle = bundle
        try:
            from training.importance import sampling_parameters
        except ImportError as e:  # pragma: no cover - a partial checkout
            self.fn, self.error = None, f"training.importance is not importable ({e})"
        else:
            self.fn, self.error = sampling_parameters, None

    def files(self) -> dict[str, bool]:
        """Which of the sampling files are in the bundle folder."""
        folder = getattr(self.bundle, "path", None)
        names = {"labels": "is_labels.json", "predictor": "importance_sampling.pt"}
        return {k: bool(folder and (folder / f).is_file()) for k, f in names.items()}

    @property
    def available(self) -> bool:
        """Importable; the label and predictor files may still be missing (503 per call)."""
        return self.fn is not None

    def parameters(self, model: str, name_or_latent: str | np.ndarray) -> dict:
        """The schema document for a material name (known to the bundle or the labels) or a
        (latent_dim,) latent."""
        if model not in MODELS:
            raise Invalid(f"unknown sampling model {quoted(model)} ({' or '.join(MODELS)})")
        if self.fn is None:
            raise Unavailable(f"{UNAVAILABLE}: {self.error}")
        if not isinstance(name_or_latent, str):
            name_or_latent = np.asarray(name_or_latent, dtype=np.float32)
        try:
            return self.fn(name_or_latent, model=model, bundle=self.bundle)
        except FileNotFoundError as e:
            raise Unavailable(f"{UNAVAILABLE}: {e}") from None
        except KeyError as e:
            raise NotFound(str(e.args[0]) if e.args else str(e)) from None
        except ValueError as e:
            raise Invalid(str(e)) from None
