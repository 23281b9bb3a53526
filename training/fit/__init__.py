"""Fitting NBRDFs to any BRDF source (``nbrdf fit``, ``nbrdf fit-batch``).

``fit_brdf(brdf, cfg)`` -> ``FitResult``; ``fit_to_file(source, out, cfg)`` also writes the
weights and the JSON report. Configuration: ``FitConfig`` (recommended recipe as defaults),
``paper_config()`` (the paper's recipe).
"""

from training.fit.config import PAPER_RECIPE, FitConfig, paper_config
from training.fit.run import fit_brdf, fit_to_file, report_path
from training.fit.train import FitResult, eq1_loss

__all__ = [
    "PAPER_RECIPE",
    "FitConfig",
    "FitResult",
    "eq1_loss",
    "fit_brdf",
    "fit_to_file",
    "paper_config",
    "report_path",
]
