"""Dependency aliases: routes read ``def decode(body: DecodeIn, latent: LatentDep)``."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from server.render.service import RenderService
from server.services.catalog import Catalog
from server.services.embedding import EmbeddingService
from server.services.importance import ImportanceService
from server.services.latent import LatentService
from server.services.saved import SavedStore
from server.settings import Settings, get_settings


def get_catalog(request: Request) -> Catalog:
    return request.app.state.catalog


def get_latent(request: Request) -> LatentService:
    return request.app.state.latent


def get_embedding(request: Request) -> EmbeddingService:
    return request.app.state.embedding


def get_renders(request: Request) -> RenderService:
    return request.app.state.renders


def get_store(request: Request) -> SavedStore:
    return request.app.state.store


def get_importance(request: Request) -> ImportanceService:
    return request.app.state.importance


SettingsDep = Annotated[Settings, Depends(get_settings)]
CatalogDep = Annotated[Catalog, Depends(get_catalog)]
LatentDep = Annotated[LatentService, Depends(get_latent)]
EmbeddingDep = Annotated[EmbeddingService, Depends(get_embedding)]
RenderDep = Annotated[RenderService, Depends(get_renders)]
StoreDep = Annotated[SavedStore, Depends(get_store)]
ImportanceDep = Annotated[ImportanceService, Depends(get_importance)]
