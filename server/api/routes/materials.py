"""GET /api/materials, /api/materials/{name}, /api/materials/{name}/weights."""

from __future__ import annotations

from typing import Literal
from urllib.parse import quote

from fastapi import APIRouter, Query, Response
from fastapi.responses import JSONResponse

from server.api.deps import CatalogDep
from server.api.params import NamePath
from server.api.schemas import MaterialOut, MaterialsOut, errors
from server.services.catalog import Entry
from training.formats import browser_bin, keras_h5, mitsuba_npy, nbrdf_json

router = APIRouter(tags=["materials"])

WEIGHT_FORMATS = {
    "json": ("application/json", ".nbrdf.json"),
    "bin": ("application/octet-stream", ".nbrdf.bin"),
    "npy": ("application/zip", ".npy.zip"),
    "h5": ("application/x-hdf5", ".h5"),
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
    format: Literal["json", "bin", "npy", "h5"] = Query("json"),
) -> Response:
    """Original weights where present, else decoded; ``npy`` is a zip in the Mitsuba 0.6
    plugin layout."""
    w = catalog.weights(name)
    media, suffix = WEIGHT_FORMATS[format]
    headers = {"Content-Disposition": f'attachment; filename="{name}{suffix}"'}
    if format == "json":
        return JSONResponse(nbrdf_json.to_document(w), headers=headers)
    if format == "bin":
        body = browser_bin.to_bytes(w)
    elif format == "npy":
        body = mitsuba_npy.to_zip(w, name)
    else:
        body = keras_h5.to_bytes(w)
    return Response(body, media_type=media, headers=headers)
