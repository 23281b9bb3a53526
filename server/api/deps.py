"""Dependency aliases: routes read ``def decode(body: DecodeIn, latent: LatentDep)``.

The getters are ``async def``: they only read ``app.state``, and FastAPI runs a plain ``def``
dependency in its thread pool (a thread hop per dependency per request)."""

from __future__ import annotations

from typing import Annotated

from fastapi import Depends, Request

from server.render.service import RenderService
from server.services.catalog import Catalog
from server.services.embedding import EmbeddingService
from server.services.importance import ImportanceService
from server.services.latent import LatentService
from server.services.saved import SavedStore
from server.settings import Settings


async def get_app_settings(request: Request) -> Settings:
    """The app's settings (``create_app``'s), from ``app.state``. Not through
    ``app.dependency_overrides``: while that is non-empty FastAPI re-analyses the signature of
    every dependency of a route (``get_dependant``) on every request."""
    return request.app.state.settings


async def get_catalog(request: Request) -> Catalog:
    return request.app.state.catalog


async def get_latent(request: Request) -> LatentService:
    return request.app.state.latent


async def get_embedding(request: Request) -> EmbeddingService:
    return request.app.state.embedding


async def get_renders(request: Request) -> RenderService:
    return request.app.state.renders


async def get_store(request: Request) -> SavedStore:
    return request.app.state.store


async def get_importance(request: Request) -> ImportanceService:
    return request.app.state.importance


SettingsDep = Annotated[Settings, Depends(get_app_settings)]
CatalogDep = Annotated[Catalog, Depends(get_catalog)]
LatentDep = Annotated[LatentService, Depends(get_latent)]
EmbeddingDep = Annotated[EmbeddingService, Depends(get_embedding)]
RenderDep = Annotated[RenderService, Depends(get_renders)]
StoreDep = Annotated[SavedStore, Depends(get_store)]
ImportanceDep = Annotated[ImportanceService, Depends(get_importance)]
