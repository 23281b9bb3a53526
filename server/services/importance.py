"""Importance-sampling parameters (issue 5 section 5) from ``training.importance``.

The sampling package provides the function that maps a material name or a latent to the
documented JSON schema; until it is present these calls answer 503 naming what is missing.
"""

from __future__ import annotations

import importlib
from typing import Any

import numpy as np

from server.services.errors import Invalid, Unavailable

MODELS = ("phong", "ggx")


class ImportanceService:
    def __init__(self, bundle: Any | None):
        self.bundle = bundle
        self.fn, self.error = self._find()

    @staticmethod
    def _find():
        try:
            mod = importlib.import_module("training.importance.api")
        except ImportError as e:
            return None, f"training.importance.api is not available ({e})"
        fn = getattr(mod, "sampling_parameters", None)
        if fn is None:
            return None, "training.importance.api has no sampling_parameters()"
        return fn, None

    @property
    def available(self) -> bool:
        return self.fn is not None

    def parameters(self, model: str, name: str | None = None, latent=None) -> dict:
        if model not in MODELS:
            raise Invalid(f"unknown sampling model {model!r} ({' or '.join(MODELS)})")
        if self.fn is None:
            raise Unavailable(f"importance sampling is not available: {self.error}")
        if latent is not None:
            latent = np.asarray(latent, dtype=np.float32)
        return self.fn(model=model, name=name, latent=latent, bundle=self.bundle)
