"""The paper's Eq. 1 (Sztrajman et al. 2021), written once: the error of a predicted BRDF
against a true one, per direction pair and channel,

    | log(1 + f_true cos theta_i) - log(1 + f_pred cos theta_i) |,

and its mean over pairs and channels is the fitting loss and the evaluation's ``log_l1``.

Conventions (``training.conventions``): ``f`` is f_r in linear RGB *without* the cosine,
(..., N, 3); ``cos`` is cos(theta_i) = wi.z of the incident direction, broadcast against
``f``: (..., N, 1) (or (N,) for a single channel (N,)). The fitting code stores the true side
once as the log-target ``eq1_target(f_true, cos)`` (``training.fit.dataset.TrainingSet``) and
compares predictions with it by ``eq1_residual``; ``eq1_error`` takes both BRDF values.

Every function accepts numpy arrays or torch tensors (same type out as in), and evaluates
exactly the expression above (``log1p`` of the product, then the difference), so the values
are bit-identical to writing it out by hand.
"""

from __future__ import annotations

from typing import Any

from training.conventions import _xp


def eq1_target(f: Any, cos: Any) -> Any:
    """log(1 + f cos): (..., N, 3) f_r without the cosine, (..., N, 1) cos theta_i ->
    (..., N, 3), the log-target a prediction is compared with."""
    return _xp(f).log1p(f * cos)


def eq1_residual(f_pred: Any, cos: Any, target: Any) -> Any:
    """Eq. 1 per pair and channel against a precomputed target: (..., N, 3) predicted f_r,
    (..., N, 1) cos theta_i, (..., N, 3) ``eq1_target(f_true, cos)`` -> (..., N, 3)
    | log(1 + f_pred cos) - target | (take the mean for the loss)."""
    return abs(eq1_target(f_pred, cos) - target)


def eq1_error(f_pred: Any, f_true: Any, cos: Any) -> Any:
    """Eq. 1 per pair and channel of two BRDF values: (..., N, 3) f_r each, (..., N, 1)
    cos theta_i -> (..., N, 3) | log(1 + f_true cos) - log(1 + f_pred cos) |."""
    return abs(eq1_target(f_true, cos) - eq1_target(f_pred, cos))
