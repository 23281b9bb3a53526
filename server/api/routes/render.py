"""GET/POST /api/render: a sphere under one directional light, rendered by moderngl on the
headless EGL context with the shared GLSL MLP (frame in ``server.render.shaders``).

PNG: round(255 clip(L, 0, 1)^(1/2.2)), mapped in the fragment shader; ``format=npy``: the
linear float32 (size, size, 3) image; ``format=exr``: the same image as a float32 RGB OpenEXR
file (``training.formats.exr``, encoded in the thread pool: about 130 ms at 1024 px).

The routes are ``async def``: they await the GL thread's result on the event loop instead of
blocking a thread-pool thread on it. What could block or must match the other routes bit for
bit (weights read from disk or the saved-materials database, a latent's decode: see
``_body_weights``) runs in the thread pool; a warm GET (weights in memory) needs no thread but
the GL one. PNG encoding runs on the loop (zlib releases the GIL).
"""

from __future__ import annotations

from typing import Annotated

from fastapi import APIRouter, Query, Response
from starlette.concurrency import run_in_threadpool

from server.api.deps import CatalogDep, LatentDep, RenderDep, SettingsDep
from server.api.params import Decimal, Digits
from server.api.render_limits import (
    DEFAULT_FORMAT,
    DEFAULTS,
    EXPOSURE,
    LIGHT_PHI_DEG,
    LIGHT_THETA_DEG,
    MAX_GL_WIDTH,
    MIN_SIZE,
    Format,
)
from server.api.schemas import (
    BODY_ERRORS,
    NAME_CHARS,
    NAME_EXAMPLE,
    NAME_PATTERN,
    RenderIn,
    errors,
    setting,
)
from server.render.gl import GGXParams, RenderParams
from server.render.service import encode_npy, encode_png
from server.services.errors import Invalid, quoted
from server.services.latent import check_latent
from server.settings import Settings
from training.analytic import GGX, parse_spec
from training.formats import exr, nbrdf_json
from training.weights import NetworkWeights

router = APIRouter(tags=["render"])
IMAGE = {200: {"content": {"image/png": {}, "application/octet-stream": {}, "image/x-exr": {}}}}


def _params(settings: Settings, size: int, theta: float, phi: float, exposure: float):
    if size > settings.max_render_size:
        raise Invalid(
            f"size {size} is over the limit {settings.max_render_size} (NBRDF_MAX_RENDER_SIZE)"
        )
    return RenderParams(size=size, light_theta=theta, light_phi=phi, exposure=exposure)


def gl_drawable(w: NetworkWeights) -> bool:
    return len(w.hidden) == 2 and max(w.hidden) <= MAX_GL_WIDTH


def ggx_params(spec: str) -> GGXParams:
    """``analytic=`` -> GGXParams; Invalid for a bad spec or another model."""
    try:
        brdf = parse_spec(spec)
    except ValueError as e:
        raise Invalid(f"analytic={quoted(spec)}: {e}") from None
    if not isinstance(brdf, GGX):
        raise Invalid(
            f"analytic={quoted(spec)}: the GL renderer draws analytic ggx only, got {brdf.model}"
        )
    return GGXParams(alpha=brdf.alpha, kd=tuple(brdf.kd), ks=tuple(brdf.ks))


def _check_gl(w: NetworkWeights) -> NetworkWeights:
    if not gl_drawable(w):
        raise Invalid(
            f"the GL renderer takes two hidden layers of at most {MAX_GL_WIDTH} units, "
            f"got hidden {list(w.hidden)}"
        )
    return w


def reply(img, fmt: str, name: str) -> Response:
    """``img``: the linear float image for npy and exr, the uint8 display values for png."""
    if fmt == "exr":
        return exr_reply(exr.to_bytes(img), name)
    if fmt == "npy":
        return Response(
            encode_npy(img),
            media_type="application/octet-stream",
            headers={"Content-Disposition": f'attachment; filename="{name}.npy"'},
        )
    return Response(encode_png(img), media_type="image/png")


def exr_reply(body: bytes, name: str) -> Response:
    return Response(
        body,
        media_type="image/x-exr",
        headers={"Content-Disposition": f'attachment; filename="{name}.exr"'},
    )


async def reply_async(img, fmt: str, name: str) -> Response:
    """``reply``, with the EXR encoding (tens of ms) in the thread pool, off the event loop."""
    if fmt == "exr":
        return exr_reply(await run_in_threadpool(exr.to_bytes, img), name)
    return reply(img, fmt, name)


Size = Annotated[
    int,
    Query(
        ge=MIN_SIZE,
        description="image edge in pixels, at most NBRDF_MAX_RENDER_SIZE",
        json_schema_extra=setting("max_render_size"),
    ),
    Digits,
]
Theta = Annotated[
    float,
    Query(ge=LIGHT_THETA_DEG[0], le=LIGHT_THETA_DEG[1], allow_inf_nan=False, description="degrees"),
    Decimal,
]
Phi = Annotated[
    float,
    Query(ge=LIGHT_PHI_DEG[0], le=LIGHT_PHI_DEG[1], allow_inf_nan=False, description="degrees"),
    Decimal,
]
Exposure = Annotated[float, Query(ge=EXPOSURE[0], le=EXPOSURE[1], allow_inf_nan=False), Decimal]
Material = Annotated[
    str | None,
    Query(
        min_length=1,
        max_length=NAME_CHARS,
        pattern=NAME_PATTERN,
        description="a material name",
        examples=[NAME_EXAMPLE],
    ),
]


async def _weights(catalog, name: str) -> NetworkWeights:
    w = catalog.loaded_weights(name)
    return w if w is not None else await run_in_threadpool(catalog.weights, name)


@router.get("/render", responses={**IMAGE, **errors(404, 422, 503)}, response_class=Response)
async def render_get(
    catalog: CatalogDep,
    renders: RenderDep,
    settings: SettingsDep,
    material: Material = None,
    analytic: Annotated[str | None, Query(description="e.g. ggx:alpha=0.1,kd=0.5,ks=0.04")] = None,
    size: Size = DEFAULTS.size,
    light_theta: Theta = DEFAULTS.light_theta,
    light_phi: Phi = DEFAULTS.light_phi,
    exposure: Exposure = DEFAULTS.exposure,
    format: Format = DEFAULT_FORMAT,
) -> Response:
    """Render a material of the catalog (``material``) or an analytic GGX (``analytic``).
    Warm requests are usually answered before this, with the same result, by
    ``server.api.fast_render``."""
    params = _params(settings, size, light_theta, light_phi, exposure)
    if (material is None) == (analytic is None):
        raise Invalid("give exactly one of material= or analytic=")
    if analytic is not None:
        img = await renders.ggx_async(ggx_params(analytic), params, display=format == "png")
        return await reply_async(img, format, "ggx")
    w = _check_gl(await _weights(catalog, material))
    img = await renders.nbrdf_async(w, params, display=format == "png")
    return await reply_async(img, format, material)


@router.post(
    "/render", responses={**IMAGE, **errors(*BODY_ERRORS, 404, 503)}, response_class=Response
)
async def render_post(
    body: RenderIn,
    catalog: CatalogDep,
    latent: LatentDep,
    renders: RenderDep,
    settings: SettingsDep,
) -> Response:
    """Render from exactly one of ``latent``, ``weights`` (a .nbrdf.json document), ``material``."""
    given = [k for k in ("latent", "weights", "material") if getattr(body, k) is not None]
    if len(given) != 1:
        raise Invalid(f"give exactly one of latent, weights, material (got {given or 'none'})")
    params = _params(settings, body.size, body.light_theta, body.light_phi, body.exposure)
    w = await run_in_threadpool(_body_weights, body, catalog, latent)
    img = await renders.nbrdf_async(_check_gl(w), params, display=body.format == "png")
    return await reply_async(img, body.format, w.name or "render")


def _body_weights(body: RenderIn, catalog, latent) -> NetworkWeights:
    """The weights of a POST body. In the thread pool, like ``POST /api/decode``: torch's
    results can differ in the last bit between threads (its per-thread thread settings), and
    a latent must decode to the weights ``/api/decode`` returns."""
    if body.latent is not None:
        return latent.decode(check_latent(latent.bundle, body.latent)[None])[0]
    if body.weights is not None:
        return nbrdf_json.from_document(body.weights, where="weights")
    return catalog.weights(body.material)
