"""GET /api/embedding?method=tsne|pca: 2-D coordinates of all materials."""

from __future__ import annotations

from typing import Literal

from fastapi import APIRouter

from server.api.deps import EmbeddingDep
from server.api.schemas import EmbeddingOut, errors

router = APIRouter(tags=["latent space"])


@router.get("/embedding", responses=errors(422, 503))
def embedding(emb: EmbeddingDep, method: Literal["tsne", "pca"] = "tsne") -> EmbeddingOut:
    return EmbeddingOut(method=method, points=emb.points(method))
