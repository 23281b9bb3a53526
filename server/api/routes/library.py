"""Saved materials: POST/GET /api/library, GET/DELETE /api/library/{name} (SQLite, WAL)."""

from __future__ import annotations

from urllib.parse import quote

from fastapi import APIRouter

from server.api.deps import CatalogDep, LatentDep, StoreDep
from server.api.params import NamePath
from server.api.schemas import BODY_ERRORS, SavedList, SavedOut, SaveIn, errors
from server.services.errors import Conflict, Invalid, quoted
from server.services.latent import check_latent
from server.services.saved import SavedMaterial
from training.formats import nbrdf_json
from training.library import validate_name
from training.weights import NetworkWeights

router = APIRouter(tags=["saved materials"])


def saved_out(s: SavedMaterial) -> SavedOut:
    return SavedOut(
        name=s.name,
        created=s.created,
        latent=None if s.latent is None else [float(v) for v in s.latent],
        hidden=list(s.weights.hidden),
        url=f"/api/materials/{quote(s.name)}",
    )


@router.post("/library", status_code=201, responses=errors(*BODY_ERRORS, 409, 503))
def save(body: SaveIn, catalog: CatalogDep, latent: LatentDep, store: StoreDep) -> SavedOut:
    """Store a user-made material from exactly one of ``latent`` or ``weights``."""
    try:
        name = validate_name(body.name)
    except ValueError as e:
        raise Invalid(str(e)) from None
    if (body.latent is None) == (body.weights is None):
        raise Invalid("give exactly one of latent or weights")
    if name in catalog.builtin_names():
        raise Conflict(f"{quoted(name)} is a built-in material; choose another name")
    z = None
    if body.latent is not None:
        z = check_latent(latent.bundle, body.latent)
        w = latent.decode(z[None], [name])[0]
    else:
        w = nbrdf_json.from_document(body.weights, where="weights")
    w = NetworkWeights(w.layers, w.anisotropic, name, w.source or "user", dict(w.extra))
    return saved_out(store.add(w, z))


@router.get("/library")
def list_saved(store: StoreDep) -> SavedList:
    items = [
        SavedOut(
            name=s["name"],
            created=s["created"],
            latent=None if s["latent"] is None else [float(v) for v in s["latent"]],
            hidden=s["hidden"],
            url=f"/api/materials/{quote(s['name'])}",
        )
        for s in store.summaries()
    ]
    return SavedList(count=len(items), materials=items)


@router.get("/library/{name}", responses=errors(404, 422))
def get_saved(name: NamePath, store: StoreDep) -> SavedOut:
    return saved_out(store.get(name))


@router.delete("/library/{name}", responses=errors(404, 422))
def delete_saved(name: NamePath, store: StoreDep) -> dict:
    store.delete(name)
    return {"deleted": name}
