"""Parametric BRDF baselines (GGX, Blinn-Phong, Cook-Torrance, ABC, SGD) fitted with the
paper's loss, for Table 1 style comparisons."""

from training.baselines.fit import FittedBaseline, fit_baseline
from training.baselines.models import BASELINES

__all__ = ["BASELINES", "FittedBaseline", "fit_baseline"]
