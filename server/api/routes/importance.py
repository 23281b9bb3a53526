"""Importance-sampling parameters in the documented schema (``training.importance.schema``),
as JSON or, with ``download=true``, a file download."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter
from fastapi.responses import JSONResponse

from server.api.deps import CatalogDep, ImportanceDep
from server.api.params import NamePath
from server.api.schemas import BODY_ERRORS, ImportanceIn, errors
from server.services.latent import check_latent

router = APIRouter(tags=["importance sampling"])


def _reply(doc: dict, filename: str, download: bool) -> JSONResponse:
    headers = {"Content-Disposition": f'attachment; filename="{filename}"'} if download else {}
    return JSONResponse(doc, headers=headers)


@router.get("/materials/{name}/importance-sampling", responses=errors(404, 422, 503))
def material_parameters(
    name: NamePath,
    catalog: CatalogDep,
    importance: ImportanceDep,
    model: Literal["phong", "ggx"] = "phong",
    download: bool = False,
) -> JSONResponse:
    """Fitted parameters for bundle/library materials; predicted from the latent otherwise."""
    e = catalog.entry(name)  # 404 / 422 first
    known = catalog.bundle is not None and name in catalog.bundle.names()
    ref = name if known and not e.saved else catalog.latent(name)
    doc = importance.parameters(model, ref)
    return _reply(doc, f"{name}.{model}.sampling.json", download)


@router.post("/importance-sampling", responses=errors(*BODY_ERRORS, 503))
def latent_parameters(
    body: ImportanceIn, catalog: CatalogDep, importance: ImportanceDep, download: bool = False
) -> JSONResponse:
    """Parameters predicted from a latent (flags when it is out of distribution)."""
    z = check_latent(catalog.require_bundle(), body.latent)
    doc = importance.parameters(body.model, z)
    return _reply(doc, f"latent.{body.model}.sampling.json", download)
