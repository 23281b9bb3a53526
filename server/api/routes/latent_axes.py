"""GET /api/latent-axes: principal axes and attribute directions of the latent space."""

from __future__ import annotations

from fastapi import APIRouter

from server.api.deps import CatalogDep
from server.api.schemas import LatentAxesOut, errors
from server.services.latent_axes import axes_for

router = APIRouter(tags=["latent space"])


@router.get("/latent-axes", responses=errors(503))
def latent_axes(catalog: CatalogDep) -> LatentAxesOut:
    """The first 8 principal axes of the training latents and the glossiness, brightness and
    metallic directions (unit vectors; ``latent + units * scale * vector`` moves a latent by
    ``units`` standard deviations of the training latents). Computed once for the shipped
    bundle by ``python -m training.latent_axes``; 503 for a bundle they were not computed for."""
    return LatentAxesOut.model_validate(axes_for(catalog.require_bundle()))
