"""Importance-sampling parameters (issue 5 section 5 schema), as JSON or a file download."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter
from fastapi.responses import JSONResponse

from server.api.deps import CatalogDep, ImportanceDep
from server.api.schemas import ImportanceIn
from server.services.latent import check_latent

router = APIRouter(tags=["importance sampling"])


def _reply(doc: dict, filename: str, download: bool) -> JSONResponse:
    headers = {"Content-Disposition": f'attachment; filename="{filename}"'} if download else {}
    return JSONResponse(doc, headers=headers)


@router.get("/materials/{name}/importance-sampling")
def material_parameters(
    name: str,
    catalog: CatalogDep,
    importance: ImportanceDep,
    model: Literal["phong", "ggx"] = "ggx",
    download: bool = False,
) -> JSONResponse:
    catalog.entry(name)  # 404 / 422 first
    doc = importance.parameters(model, name=name, latent=catalog.latent(name))
    return _reply(doc, f"{name}.{model}.is.json", download)


@router.post("/importance-sampling")
def latent_parameters(
    body: ImportanceIn, catalog: CatalogDep, importance: ImportanceDep, download: bool = False
) -> JSONResponse:
    z = check_latent(catalog.require_bundle(), body.latent)
    doc = importance.parameters(body.model, latent=z)
    return _reply(doc, f"latent.{body.model}.is.json", download)
