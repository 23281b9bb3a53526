"""Request and response bodies. Latents and numbers are checked for NaN/Inf here (JSON
parsers accept ``NaN``); the latent's exact length is checked against the loaded bundle."""

from __future__ import annotations

import math
from typing import Annotated, Any, Literal

from pydantic import AfterValidator, BaseModel, ConfigDict, Field

MAX_LATENT = 1024
"""schema bound on latent length; the bundle's latent_dim (32) is checked by the services"""


def _finite_list(values: list[float]) -> list[float]:
    bad = [i for i, v in enumerate(values) if not math.isfinite(v)]
    if bad:
        raise ValueError(f"values must be finite numbers; NaN or Inf at index {bad[:8]}")
    return values


T = Annotated[float, Field(ge=-10, le=11, allow_inf_nan=False)]
Latent = Annotated[
    list[float],
    Field(min_length=1, max_length=MAX_LATENT, description="latent vector (32 numbers)"),
    AfterValidator(_finite_list),
]
NbrdfDocument = Annotated[
    dict[str, Any], Field(description="a .nbrdf.json document (docs/formats.md, version 1)")
]
MaterialName = Annotated[str, Field(min_length=1, max_length=128)]


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid")


class DecodeIn(Strict):
    latent: Latent


class DecodeOut(BaseModel):
    nbrdf: NbrdfDocument
    flags: dict[str, Any]
    """out_of_distribution, mahalanobis, non_physical, clamped ... (training.bundle.flags)"""


class InterpolateIn(Strict):
    a: MaterialName | Latent
    b: MaterialName | Latent
    t: T | Annotated[list[T], Field(min_length=1, max_length=64)] = 0.5
    """0 = a, 1 = b; values outside [0, 1] extrapolate (within [-10, 11])"""
    space: Literal["latent", "weights"] = "latent"


class InterpolateOut(BaseModel):
    space: str
    t: list[float]
    latents: list[list[float]] | None
    """the interpolated latents (latent space only)"""
    nbrdf: list[NbrdfDocument]
    flags: list[dict[str, Any]] | None


class GenerateIn(Strict):
    n: int = Field(8, ge=1, le=64)
    seed: int = Field(0, ge=0, le=2**32 - 1)
    near: MaterialName | None = None
    spread: Annotated[float, Field(gt=0, le=10, allow_inf_nan=False)] | None = None


class Generated(BaseModel):
    latent: list[float]
    nbrdf: NbrdfDocument
    flags: dict[str, Any]


class GenerateOut(BaseModel):
    distribution: str
    materials: list[Generated]


class MaterialOut(BaseModel):
    name: str
    database: str
    has_weights: bool
    decoded: bool
    saved: bool
    latent: list[float] | None
    tsne: list[float] | None
    pca: list[float] | None
    split: str | None
    albedo: list[float] | None
    thumbnail_url: str
    weights_url: str


class MaterialsOut(BaseModel):
    count: int
    source: str
    materials: list[MaterialOut]


class EmbeddingPoint(BaseModel):
    name: str
    database: str
    x: float
    y: float
    approximate: bool
    """placed by projection or nearest neighbours (materials outside the fitted embedding)"""


class EmbeddingOut(BaseModel):
    method: str
    points: list[EmbeddingPoint]


class SaveIn(Strict):
    name: MaterialName
    latent: Latent | None = None
    weights: NbrdfDocument | None = None


class SavedOut(BaseModel):
    name: str
    created: float
    latent: list[float] | None
    hidden: list[int]
    url: str


class SavedList(BaseModel):
    count: int
    materials: list[SavedOut]


class RenderIn(Strict):
    latent: Latent | None = None
    weights: NbrdfDocument | None = None
    material: MaterialName | None = None
    size: int = Field(256, ge=1)
    light_theta: Annotated[float, Field(ge=0, le=180, allow_inf_nan=False)] = 45.0
    light_phi: Annotated[float, Field(ge=-360, le=360, allow_inf_nan=False)] = 0.0
    exposure: Annotated[float, Field(ge=0, le=1e6, allow_inf_nan=False)] = 1.0
    format: Literal["png", "npy"] = "png"


class ImportanceIn(Strict):
    latent: Latent
    model: Literal["phong", "ggx"] = "phong"
