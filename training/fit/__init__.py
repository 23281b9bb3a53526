"""Fitting NBRDFs to any BRDF source (``nbrdf fit``, ``nbrdf fit-batch``).

``fit_brdf(brdf, cfg)`` -> ``FitResult``; ``fit_to_file(source, out, cfg)`` also writes the
weights and the JSON report. Configuration: ``FitConfig`` (recommended recipe as defaults),
``paper_config()`` (the paper's recipe).

The names load on first use, so importing ``training.fit.config`` (the CLI's option
defaults) does not import torch.
"""

from __future__ import annotations

import importlib
from typing import Any

_EXPORTS = {
    "PAPER_RECIPE": "training.fit.config",
    "FitConfig": "training.fit.config",
    "paper_config": "training.fit.config",
    "fit_brdf": "training.fit.run",
    "fit_to_file": "training.fit.run",
    "report_path": "training.fit.outputs",
    "FitResult": "training.fit.train",
}

__all__ = sorted(_EXPORTS)


def __getattr__(name: str) -> Any:
    module = _EXPORTS.get(name)
    if module is None:
        raise AttributeError(f"module 'training.fit' has no attribute {name!r}")
    return getattr(importlib.import_module(module), name)
