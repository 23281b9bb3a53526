"""GET /api/materials, /api/materials/{name}, /api/materials/{name}/weights,
/api/materials/{name}/glsl."""

from __future__ import annotations

from typing import Annotated, Literal
from urllib.parse import quote

from fastapi import APIRouter, Query, Response
from fastapi.responses import JSONResponse, PlainTextResponse

from server.api.deps import CatalogDep
from server.api.params import NamePath
from server.api.schemas import MaterialOut, MaterialsOut, errors
from server.render.glsl_export import Target, material_glsl
from server.services.catalog import Entry
from server.services.errors import Invalid
from training.formats import browser_bin, keras_h5, mitsuba_npy, nbrdf_json

router = APIRouter(tags=["materials"])

WEIGHT_FORMATS = {
    "json": ("application/json", ".nbrdf.json"),
    "bin": ("application/octet-stream", ".nbrdf.bin"),
    "npy": ("application/zip", ".npy.zip"),
    "h5": ("application/x-hdf5", ".h5"),
    "binary": ("application/octet-stream", ".binary"),
}


def material_out(e: Entry) -> MaterialOut:
    q = quote(e.name)
    return MaterialOut(
        name=e.name,
        database=e.database,
        has_weights=e.has_weights,
        decoded=e.decoded,
        saved=e.saved,
        latent=None if e.latent is None else [float(v) for v in e.latent],
        tsne=None if e.tsne is None else list(e.tsne),
        pca=None if e.pca is None else list(e.pca),
        split=e.split,
        albedo=None if e.albedo is None else list(e.albedo),
        thumbnail_url=f"/api/render?material={q}&size=64",
        weights_url=f"/api/materials/{q}/weights?format=json",
    )


@router.get("/materials")
def list_materials(catalog: CatalogDep) -> MaterialsOut:
    items = [material_out(e) for e in catalog.entries()]
    return MaterialsOut(count=len(items), source=catalog.source, materials=items)


@router.get("/materials/{name}", responses=errors(404, 422))
def get_material(name: NamePath, catalog: CatalogDep) -> MaterialOut:
    return material_out(catalog.entry(name))


@router.get(
    "/materials/{name}/weights",
    responses={
        200: {"content": {m: {} for m, _ in WEIGHT_FORMATS.values()}},
        **errors(404, 422, 503),
    },
)
def get_weights(
    name: NamePath,
    catalog: CatalogDep,
    format: Literal["json", "bin", "npy", "h5", "binary"] = Query("json"),
) -> Response:
    """Original weights where present, else decoded; ``npy`` is a zip in the Mitsuba 0.6
    plugin layout; ``binary`` the network tabulated as a MERL table (90 x 90 x 180 bins, the
    reciprocal mean (f_r(wi, wo) + f_r(wo, wi)) / 2 at each; 34,992,012 bytes, about 2 s the
    first time, then cached)."""
    media, suffix = WEIGHT_FORMATS[format]
    headers = {"Content-Disposition": f'attachment; filename="{name}{suffix}"'}
    if format == "binary":
        return Response(catalog.merl_binary(name), media_type=media, headers=headers)
    w = catalog.weights(name)
    if format == "json":
        return JSONResponse(nbrdf_json.to_document(w), headers=headers)
    if format == "bin":
        body = browser_bin.to_bytes(w)
    elif format == "npy":
        body = mitsuba_npy.to_zip(w, name)
    else:
        body = keras_h5.to_bytes(w)
    return Response(body, media_type=media, headers=headers)


@router.get(
    "/materials/{name}/glsl",
    responses={
        200: {"content": {"text/plain": {"schema": {"type": "string"}}}},
        **errors(404, 422),
    },
)
def get_glsl(
    name: NamePath,
    catalog: CatalogDep,
    target: Annotated[Target, Query(description="webgl2 (GLSL ES 3.00) or gl330")] = "webgl2",
) -> PlainTextResponse:
    """The material as GLSL: ``vec3 nbrdf_fr(vec3 wi, vec3 wo, bool anisotropic)``, the shared
    forward pass with the weights baked in as constants, after a comment stating the frame
    (n = +z, wi towards the light, wo towards the viewer, both away from the surface; f_r
    linear RGB without the cosine). ``webgl2`` is the page's "Copy GLSL snippet"."""
    w = catalog.weights(name)
    try:
        text = material_glsl(w, name, target)
    except ValueError as e:
        raise Invalid(f"material {name}: {e}") from None
    suffix = ".glsl" if target == "gl330" else ".webgl2.glsl"
    return PlainTextResponse(
        text, headers={"Content-Disposition": f'attachment; filename="{name}{suffix}"'}
    )
