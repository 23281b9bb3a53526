"""The app factory: ``uvicorn --factory server.main:create_app`` (what ``nbrdf serve`` runs).

The lifespan loads everything once into ``app.state``: the released weights (when the data is
fetched), the autoencoder bundle, the saved-materials database, the GL render service. Routes
are under ``/api`` (wrong methods and unknown paths answered by ``server.api.methods``); the
browser app (``web/``) at ``/``; the shared GLSL (``training.glsl.SHARED``: the MLP, the sphere
frame, GGX, the sky) at ``/glsl/<name>``, e.g. ``/glsl/nbrdf_mlp.glsl``; the golden vectors at
``/golden/golden_vectors.json``; docs at ``/docs``.
"""

from __future__ import annotations

import logging
import sys
from contextlib import asynccontextmanager

from fastapi import FastAPI
from fastapi.responses import FileResponse, HTMLResponse
from fastapi.staticfiles import StaticFiles

from server.api.docs_pages import install_docs
from server.api.fast_render import RenderFastPath
from server.api.methods import ApiMethods
from server.api.openapi import install_openapi
from server.api.routes import (
    embedding,
    health,
    importance,
    latent,
    latent_axes,
    library,
    lod,
    materials,
    render,
)
from server.errors import BodyLimitMiddleware, install_error_handlers
from server.render.gl import default_rasterizer_threads
from server.render.service import RenderService
from server.request_log import RequestLogMiddleware
from server.services.bundle_state import load_bundle_state
from server.services.catalog import Catalog
from server.services.embedding import EmbeddingService
from server.services.importance import ImportanceService
from server.services.latent import LatentService
from server.services.saved import SavedStore
from server.settings import Settings, get_settings
from training import glsl, golden

log = logging.getLogger("nbrdf.server")

FALLBACK_PAGE = """<!doctype html><meta charset="utf-8"><title>nbrdf-explorer</title>
<h1>nbrdf-explorer</h1><p>The browser app (<code>web/index.html</code>) is not built here.
The API is running: see <a href="/docs">/docs</a> and <a href="/api/health">/api/health</a>.</p>
"""


def _configure_logging() -> None:
    for name in ("nbrdf.server", "nbrdf.server.access"):
        lg = logging.getLogger(name)
        if not lg.handlers:
            h = logging.StreamHandler(sys.stderr)
            h.setFormatter(logging.Formatter("%(message)s"))
            lg.addHandler(h)
            lg.setLevel(logging.INFO)
            lg.propagate = False


def _load_library(settings: Settings):
    if not settings.use_data or not (settings.data_dir / "nbrdf").is_dir():
        return None
    from training.library import Library

    lib = Library(settings.data_dir)
    return lib if len(lib) else None


def _limit_torch_threads(n: int):
    """torch intra-op threads -> n while the app runs (Settings.torch_threads); returns the
    function that restores the previous count (tests run many apps in one process). BLAS is
    left alone: the energy check keeps its products under OpenBLAS's threading threshold
    (``training.energy.ROWS_PER_PRODUCT``)."""
    if n <= 0:
        return lambda: None
    import torch

    before = torch.get_num_threads()
    torch.set_num_threads(n)
    return lambda: torch.set_num_threads(before)


@asynccontextmanager
async def lifespan(app: FastAPI):
    settings: Settings = app.state.settings
    restore_threads = _limit_torch_threads(settings.torch_threads)
    bundle = load_bundle_state(settings.bundle_dir)
    store = SavedStore(settings.database_path)
    catalog = Catalog(_load_library(settings), bundle, store)
    cache = settings.render_cache_items if settings.render_cache else 0
    renders = RenderService(
        cache_items=cache,
        enabled=settings.gl,
        baked_programs=settings.baked_programs,
        bake_after_pixels=settings.bake_after_pixels,
        rasterizer_threads=(
            settings.gl_threads if settings.gl_threads is not None else default_rasterizer_threads()
        ),
    )
    renders.warm()
    app.state.store = store
    app.state.catalog = catalog
    app.state.latent = LatentService(catalog)
    app.state.embedding = EmbeddingService(catalog)
    app.state.importance = ImportanceService(bundle.bundle)
    app.state.renders = renders
    log.info(
        '{"event": "startup", "source": "%s", "materials": %d, "bundle": %s, "gl": "%s"}',
        catalog.source,
        len(catalog.builtin_names()),
        "true" if bundle.bundle is not None else "false",
        renders.renderer.renderer_name if renders.available else renders.error,
    )
    try:
        yield
    finally:
        renders.close()
        store.close()
        restore_threads()
        log.info('{"event": "shutdown", "database": "closed"}')


def _glsl_source(path):
    def glsl_source() -> FileResponse:
        return FileResponse(path, media_type="text/plain; charset=utf-8")

    return glsl_source


def create_app(settings: Settings | None = None) -> FastAPI:
    settings = settings or get_settings()
    _configure_logging()
    app = FastAPI(
        title="nbrdf-explorer",
        version="0.1.0",
        summary="Neural BRDFs: materials, latent space, importance sampling, headless renders.",
        lifespan=lifespan,
        docs_url=None,
        redoc_url=None,
    )
    app.state.settings = settings
    install_docs(app)
    install_error_handlers(app)
    install_openapi(app, settings)
    for module in (
        health,
        materials,
        latent,
        latent_axes,
        embedding,
        importance,
        render,
        library,
        lod,
    ):
        app.include_router(module.router, prefix="/api")

    for name in glsl.SHARED:  # /glsl/nbrdf_mlp.glsl, /glsl/sphere_frame.glsl, ...
        app.add_api_route(
            f"/glsl/{name}", _glsl_source(glsl.shared_path(name)), include_in_schema=False
        )

    @app.get("/golden/golden_vectors.json", include_in_schema=False)
    def golden_vectors() -> FileResponse:
        return FileResponse(golden.GOLDEN_PATH, media_type="application/json")

    web = settings.web_dir

    @app.get("/", include_in_schema=False)
    def index():
        page = web / "index.html"
        return FileResponse(page) if page.is_file() else HTMLResponse(FALLBACK_PAGE)

    if web.is_dir():
        app.mount("/", StaticFiles(directory=web, html=True), name="web")

    app.state.render_fast_path = {"answered": 0}
    app.add_middleware(ApiMethods)  # innermost: /api paths never reach the static mount
    app.add_middleware(RenderFastPath)  # logged and body-limited like the route
    app.add_middleware(BodyLimitMiddleware, max_bytes=settings.max_body_bytes)
    app.add_middleware(RequestLogMiddleware)
    return app
