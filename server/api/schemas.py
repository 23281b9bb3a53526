"""Request and response bodies, and the error bodies every route documents.

Bodies are strict (``ConfigDict(strict=True)``): numbers must be JSON numbers (a float field
takes an integer, no field takes ``true`` or ``"1.5"``), integer fields whole numbers. What a
schema can say is in it: the material-name pattern, the latent's 32 finite values and their
bound, the ranges, "exactly one of" (``oneOf``, which the routes check too). What it cannot (a
weights document that makes a network, an analytic spec) the routes check and answer 422 with
a string ``detail``. Limits that come from the settings (``NBRDF_MAX_RENDER_SIZE``,
``NBRDF_MAX_BATCH``) are marked ``SETTING`` and filled in by ``server.api.openapi``."""

from __future__ import annotations

from typing import Annotated, Any, Literal

from pydantic import BaseModel, BeforeValidator, ConfigDict, Field

from server.api.render_limits import (
    DEFAULT_FORMAT,
    DEFAULTS,
    EXPOSURE,
    LIGHT_PHI_DEG,
    LIGHT_THETA_DEG,
    MIN_SIZE,
    Format,
)

LATENT_DIM = 32
"""values in a latent (the bundle's ``latent_dim``; ``check_latent`` checks the loaded one)"""
LATENT_BOUND = 1e30
"""largest magnitude of a latent value: the decoder's weights stay finite well beyond it
(1e37), the float32 limit (3.4e38) makes them NaN"""
NAME_PATTERN = r"^[A-Za-z0-9](?:\.?[A-Za-z0-9_-])*\.?$"
"""``training.library.NAME_RE`` without ``..`` (no dot after a dot), as a JSON Schema pattern;
with ``max_length=128`` it accepts exactly what ``training.library.validate_name`` accepts"""
NAME_CHARS = 128
NAME_EXAMPLE = "blue-acrylic"
SETTING = "x-nbrdf-setting"
"""schema key: the ``Settings`` field that bounds this value (``server.api.openapi``)"""


def setting(name: str) -> dict[str, str]:
    """``json_schema_extra`` of a value bounded by the setting ``name``."""
    return {SETTING: name}


def _whole(value: object) -> object:
    """A JSON number with no fraction is an integer (JSON Schema's ``integer``): 8.0 -> 8."""
    return int(value) if isinstance(value, float) and value.is_integer() else value


Int = Annotated[int, BeforeValidator(_whole)]
"""an integer field of a strict body: 8 or 8.0, not 8.5, ``true`` or ``"8"``"""
T = Annotated[float, Field(ge=-10, le=11, allow_inf_nan=False)]
TList = Annotated[
    list[T], Field(min_length=1, max_length=64, json_schema_extra=setting("max_batch"))
]
LatentValue = Annotated[float, Field(ge=-LATENT_BOUND, le=LATENT_BOUND, allow_inf_nan=False)]
Latent = Annotated[
    list[LatentValue],
    Field(
        min_length=LATENT_DIM,
        max_length=LATENT_DIM,
        description=f"latent vector ({LATENT_DIM} finite numbers)",
    ),
]
NbrdfDocument = Annotated[
    dict[str, Any], Field(description="a .nbrdf.json document (docs/formats.md, version 1)")
]
MaterialName = Annotated[
    str,
    Field(
        min_length=1,
        max_length=NAME_CHARS,
        pattern=NAME_PATTERN,
        description="1-128 letters, digits, '_', '.', '-', starting with a letter or digit, "
        "without '..'",
        examples=[NAME_EXAMPLE],
    ),
]


def exactly_one(*fields: str) -> dict[str, Any]:
    """``json_schema_extra`` of a body that takes exactly one of ``fields`` (not null)."""
    return {
        "oneOf": [{"required": [f], "properties": {f: {"not": {"type": "null"}}}} for f in fields]
    }


class Strict(BaseModel):
    model_config = ConfigDict(extra="forbid", strict=True)


class ErrorOut(BaseModel):
    """Every error but request validation: ``{"detail": "message"}``."""

    detail: str


class ValidationIssue(BaseModel):
    type: str
    loc: list[str | int]
    msg: str
    input: str | None = None
    """``repr`` of the rejected value, cut to 60 characters"""


class ValidationErrorOut(BaseModel):
    """422: the request's schema violations (a list), or a message (a string) for input that
    the schema cannot judge (exactly one of two fields, a weights document, a latent the
    loaded bundle does not take, an analytic spec)."""

    detail: list[ValidationIssue] | str


ERRORS = {
    400: "The body could not be read (not UTF-8 JSON)",
    404: "No such material (or saved material)",
    409: "The name is taken",
    413: "The body is larger than NBRDF_MAX_BODY_BYTES",
    422: "Invalid input",
    503: "A part this needs is not loaded (autoencoder bundle, GL context, importance sampling)",
}
BODY_ERRORS = (400, 413, 422)
"""what a route with a JSON body can answer before it runs"""


def errors(*codes: int) -> dict[int | str, dict[str, Any]]:
    """``responses=`` of a route that answers these error statuses."""
    return {
        c: {"model": ValidationErrorOut if c == 422 else ErrorOut, "description": ERRORS[c]}
        for c in sorted(set(codes))
    }


class DecodeIn(Strict):
    latent: Latent


class DecodeOut(BaseModel):
    nbrdf: NbrdfDocument
    flags: dict[str, Any]
    """out_of_distribution, mahalanobis, non_physical, clamped ... (training.bundle.flags)"""


class InterpolateIn(Strict):
    a: MaterialName | Latent
    b: MaterialName | Latent
    t: T | TList = 0.5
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
    n: Int = Field(8, ge=1, le=64, json_schema_extra=setting("max_batch"))
    seed: Int = Field(0, ge=0, le=2**32 - 1)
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
    """Exactly one of ``latent`` and ``weights``."""

    model_config = ConfigDict(json_schema_extra=exactly_one("latent", "weights"))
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
    """Exactly one of ``latent``, ``weights`` and ``material``."""

    model_config = ConfigDict(json_schema_extra=exactly_one("latent", "weights", "material"))
    latent: Latent | None = None
    weights: NbrdfDocument | None = None
    material: MaterialName | None = None
    size: Int = Field(DEFAULTS.size, ge=MIN_SIZE, json_schema_extra=setting("max_render_size"))
    light_theta: Annotated[
        float, Field(ge=LIGHT_THETA_DEG[0], le=LIGHT_THETA_DEG[1], allow_inf_nan=False)
    ] = DEFAULTS.light_theta
    light_phi: Annotated[
        float, Field(ge=LIGHT_PHI_DEG[0], le=LIGHT_PHI_DEG[1], allow_inf_nan=False)
    ] = DEFAULTS.light_phi
    exposure: Annotated[float, Field(ge=EXPOSURE[0], le=EXPOSURE[1], allow_inf_nan=False)] = (
        DEFAULTS.exposure
    )
    format: Format = DEFAULT_FORMAT


class ImportanceIn(Strict):
    latent: Latent
    model: Literal["phong", "ggx"] = "phong"


class PrincipalAxisOut(BaseModel):
    name: str
    """pc1 ... pc8, by decreasing variance"""
    vector: list[float]
    """unit vector in latent space (latent_dim values)"""
    scale: float
    """latent length of one unit: sqrt(eigenvalue), one standard deviation of the training
    latents along the axis"""
    variance_fraction: float
    """eigenvalue / trace of the covariance"""


class AttributeAxisOut(BaseModel):
    name: str
    """glossiness | brightness | metallic"""
    vector: list[float]
    """unit vector in latent space along which the attribute grows"""
    scale: float
    """latent length of one unit: one standard deviation of the training latents along it"""
    definition: str
    """how the attribute is measured on a decoded network (training.latent_axes)"""
    library_std: float
    """the attribute's standard deviation over the bundle's materials"""
    training_mean: float
    training_std: float


class LatentAxesOut(BaseModel):
    """Directions of the latent space: ``latent + units * scale * vector`` moves a latent by
    ``units`` standard deviations along an axis."""

    latent_dim: int
    mean: list[float]
    """mean of the training latents"""
    units: str
    principal: list[PrincipalAxisOut]
    attributes: list[AttributeAxisOut]
    bundle_manifest_sha256: str
    """sha256 of the bundle's manifest.json the axes were computed for"""
    command: str
    """the command that computed them"""
    fit: dict[str, Any]
    """how the attribute directions were fitted (split, ridge, leave-one-out validation)"""
