"""Level of detail and benchmark charts.

GET /api/materials/{name}/lod?pixels=64&budget=0.005&lighting=all&cost_model=cold  the cheapest
    model meeting the budget (largest SSIM loss at that on-screen size) and why
    (``training.lod.selector``); ``cost_model``: cold (default: uniform-block programs) or warm
    (baked programs), the measured GL costs the candidates are ordered by
GET /api/benchmarks                     the speed/accuracy and LOD charts and the table summary
GET /api/benchmarks/files/{file}        one PNG / JSON of the shipped ``training/default_lod``
"""

from __future__ import annotations

import json
import math
import re
import threading
from pathlib import Path
from typing import Annotated

from fastapi import APIRouter, Depends, Query, Request
from fastapi.responses import FileResponse

from server.api.deps import CatalogDep
from server.api.params import Decimal, Digits, NamePath
from server.api.schemas import errors
from server.services.errors import Invalid, NotFound, quoted
from training.lod import COSTS_PATH, GALLERY, GL_PATH, TABLE_PATH
from training.lod.selector import (
    COST_MODELS,
    DEFAULT_COST_MODEL,
    LIGHTING_CHOICES,
    CostModel,
    Lighting,
    candidate_costs,
    check_cost_model,
    check_request,
    choose,
)
from training.paths import LOD_DIR

router = APIRouter(tags=["level of detail"])

MAX_PIXELS = 16384
"""largest ``pixels`` (``training.lod.selector.check_request``)"""
_FILE = re.compile(r"^[A-Za-z0-9_.-]{1,100}\.(png|json)$")
_cache: dict[str, tuple[float, dict]] = {}
_lock = threading.Lock()


def get_results_dir(request: Request) -> Path:
    """``app.state.lod_results_dir`` when set (tests), else the shipped ``training/default_lod``."""
    return Path(getattr(request.app.state, "lod_results_dir", LOD_DIR))


ResultsDep = Annotated[Path, Depends(get_results_dir)]


def _json(path: Path) -> dict | None:
    """The parsed file, re-read when its mtime changes; None when missing or unreadable."""
    try:
        mtime = path.stat().st_mtime
    except OSError:
        return None
    with _lock:
        hit = _cache.get(str(path))
        if hit and hit[0] == mtime:
            return hit[1]
    try:
        doc = json.loads(path.read_text())
    except (OSError, ValueError):
        return None
    with _lock:
        _cache[str(path)] = (mtime, doc)
    return doc


@router.get("/materials/{name}/lod", responses=errors(404, 422))
def material_lod(
    name: NamePath,
    catalog: CatalogDep,
    results: ResultsDep,
    pixels: Annotated[
        int,
        Query(ge=1, le=MAX_PIXELS, description="on-screen size of the object, pixels"),
        Digits,
    ] = 64,
    budget: Annotated[
        float,
        Query(ge=0, le=1, allow_inf_nan=False, description="largest allowed SSIM loss (1 - SSIM)"),
        Decimal,
    ] = 0.005,
    lighting: Annotated[Lighting, Query(description=" | ".join(LIGHTING_CHOICES))] = "all",
    cost_model: Annotated[
        CostModel,
        Query(
            description="measured GL costs the candidates are ordered by: "
            + " | ".join(COST_MODELS)
            + " (cold: uniform-block programs, warm: baked programs)"
        ),
    ] = DEFAULT_COST_MODEL,
) -> dict:
    """The model a view of ``name`` at ``pixels`` should use under ``budget``, and why.

    ``name``: a catalog material, or an analytic material of the table that is not in the
    catalog (the anisotropic ``aniso-ggx-*`` entries of ``training.lod.aniso``)."""
    table = _json(results / TABLE_PATH.name)
    entry = (table or {}).get("materials", {}).get(name)
    if entry is None or entry.get("reference") != "analytic":
        catalog.entry(name)  # 404 for unknown materials, 422 for malformed names
    if not math.isfinite(budget):
        raise Invalid(f"budget must be a finite number, got {budget}")
    try:
        check_request(pixels, budget, lighting)
        check_cost_model(cost_model)
    except ValueError as e:
        raise Invalid(str(e)) from None
    costs = candidate_costs(
        _json(results / COSTS_PATH.name), _json(results / GL_PATH.name), cost_model
    )
    out = choose(name, entry, pixels, budget, lighting, costs)
    out["table_source"] = f"training/default_lod/{TABLE_PATH.name}" if table else None
    return out


@router.get("/benchmarks")
def benchmarks(results: ResultsDep) -> dict:
    """The gallery charts present (with URLs) and a summary of the LOD table."""
    charts = [
        {"file": f, "title": t, "url": f"/api/benchmarks/files/{f}"}
        for f, t in GALLERY
        if (results / f).is_file()
    ]
    table = _json(results / TABLE_PATH.name)
    gl = _json(results / GL_PATH.name)
    summary = None
    if table:
        summary = {
            "materials": sorted(table.get("materials", {})),
            "config": table.get("config"),
            "runs": [
                {k: r.get(k) for k in ("command", "date", "timing_s")}
                for r in table.get("runs", [])
            ],
        }
    savings = _json(results / "lod_savings.json")
    return {
        "charts": charts,
        "lod_table": summary,
        "gl_renderer": (gl or {}).get("renderer"),
        "savings": None if savings is None else savings.get("settings"),
        "savings_scenes": None
        if savings is None
        else {
            k: {"materials": v.get("materials"), "settings": v.get("settings")}
            for k, v in savings.get("scenes", {}).items()
        },
    }


@router.get("/benchmarks/files/{file}", include_in_schema=False)
def benchmark_file(file: str, results: ResultsDep) -> FileResponse:
    if not _FILE.match(file) or file.startswith("."):
        raise Invalid(f"bad file name {quoted(file)} (letters, digits, _.- ; .png or .json)")
    path = results / file
    if not path.is_file():
        raise NotFound(f"no benchmark result {file!r}")
    media = "image/png" if file.endswith(".png") else "application/json"
    return FileResponse(path, media_type=media, headers={"Cache-Control": "no-cache"})
