"""GET /api/health: status, versions and what is loaded."""

from __future__ import annotations

import platform
from importlib.metadata import PackageNotFoundError, version

from fastapi import APIRouter, Request

router = APIRouter(tags=["health"])


def _v(pkg: str) -> str | None:
    try:
        return version(pkg)
    except PackageNotFoundError:
        return None


def _manifest(bundle) -> dict | None:
    if bundle is None:
        return None
    m = getattr(bundle, "manifest", None) or {}
    return {k: m.get(k) for k in ("created_utc", "command", "seed", "n_materials")}


@router.get("/health")
def health(request: Request) -> dict:
    s = request.app.state
    catalog, renders = s.catalog, s.renders
    released = len(catalog.library) if catalog.library is not None else 0
    return {
        "status": "ok",
        "versions": {
            "nbrdf-explorer": _v("nbrdf-explorer"),
            "python": platform.python_version(),
            **{p: _v(p) for p in ("numpy", "torch", "fastapi", "moderngl")},
        },
        "loaded": {
            "source": catalog.source,
            "materials": len(catalog.builtin_names()),
            "released_weights": released,
            "bundle": catalog.bundle is not None,
            "bundle_path": catalog.bundle_state.path,
            "bundle_error": catalog.bundle_state.error,
            "bundle_manifest": _manifest(catalog.bundle),
            "saved_materials": len(s.store.names()),
            "gl_renderer": renders.renderer.renderer_name if renders.available else None,
            "gl_rasterizer_threads": (
                renders.renderer.info.get("LP_NUM_THREADS") or "Mesa default"
                if renders.available
                else None
            ),
            "gl_error": renders.error,
            "importance_sampling": s.importance.available,
            "importance_sampling_files": s.importance.files(),
            "importance_sampling_error": s.importance.error,
        },
        "render_cache": {
            "enabled": renders.cache_items > 0,
            "hits": renders.hits,
            "misses": renders.misses,
        },
        "render_programs": renders.program_cache(),
    }
