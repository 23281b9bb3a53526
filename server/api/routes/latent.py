"""POST /api/decode, /api/interpolate, /api/generate (latent space of the autoencoder)."""

from __future__ import annotations

import numpy as np
from fastapi import APIRouter

from server.api.deps import LatentDep, SettingsDep
from server.api.schemas import (
    BODY_ERRORS,
    DecodeIn,
    DecodeOut,
    GenerateIn,
    GenerateOut,
    InterpolateIn,
    InterpolateOut,
    errors,
)
from server.services.errors import Invalid
from server.services.latent import check_latent
from training.formats import nbrdf_json

router = APIRouter(tags=["latent space"])


@router.post("/decode", responses=errors(*BODY_ERRORS, 503))
def decode(body: DecodeIn, latent: LatentDep, physical_check: bool = True) -> DecodeOut:
    """Latent (32 numbers) -> a .nbrdf.json document and flags (out of distribution,
    non-physical, clamped). ``physical_check=false`` skips the energy check (directional albedo
    by a fixed quadrature, ``training.energy``, about 1 ms; ``non_physical`` is then null)."""
    z = check_latent(latent.bundle, body.latent)[None]
    w = latent.decode(z)[0]
    flags = latent.flags(z, physical=physical_check)[0]
    return DecodeOut(nbrdf=nbrdf_json.to_document(w), flags=flags)


@router.post("/interpolate", responses=errors(*BODY_ERRORS, 404, 503))
def interpolate(body: InterpolateIn, latent: LatentDep, settings: SettingsDep) -> InterpolateOut:
    """Between two materials (name or latent), in latent space (decoded) or weight space."""
    ts = body.t if isinstance(body.t, list) else [body.t]
    if len(ts) > settings.max_batch:
        raise Invalid(f"{len(ts)} values of t, at most {settings.max_batch}")
    out = latent.interpolate(body.a, body.b, ts, body.space)
    return InterpolateOut(
        space=body.space,
        t=ts,
        latents=out["latents"],
        nbrdf=[nbrdf_json.to_document(w) for w in out["weights"]],
        flags=out["flags"],
    )


@router.post("/generate", responses=errors(*BODY_ERRORS, 404, 503))
def generate(body: GenerateIn, latent: LatentDep, settings: SettingsDep) -> GenerateOut:
    """New materials sampled from the Gaussian fitted to the library's training latents."""
    if body.n > settings.max_batch:
        raise Invalid(f"n = {body.n}, at most {settings.max_batch}")
    out = latent.generate(body.n, body.seed, body.near, body.spread)
    mats = [
        {"latent": np.asarray(z).tolist(), "nbrdf": nbrdf_json.to_document(w), "flags": f}
        for z, w, f in zip(out["latents"], out["weights"], out["flags"])
    ]
    return GenerateOut(distribution=out["distribution"], materials=mats)
