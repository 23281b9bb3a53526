"""The latent axes shipped with the default bundle (``training/default_latent_axes.json``,
written by ``python -m training.latent_axes``), served only for the bundle they were computed
for: the sha256 of the loaded bundle's manifest.json must be the one the document records."""

from __future__ import annotations

import functools
from pathlib import Path

from server.services.errors import Unavailable
from training.bundle import sha256_file
from training.latent_axes import AXES_PATH, COMMAND, load_axes

UNAVAILABLE = "latent axes are not available"


@functools.lru_cache(maxsize=4)
def _axes(path: Path) -> dict:
    return load_axes(path)


@functools.lru_cache(maxsize=8)
def _manifest_sha256(folder: str) -> str:
    return sha256_file(Path(folder) / "manifest.json")


def axes_for(bundle, path: Path = AXES_PATH) -> dict:
    """The axes document of ``bundle``; Unavailable when it is missing or for another bundle."""
    try:
        doc = _axes(path)
    except (OSError, ValueError) as e:
        raise Unavailable(f"{UNAVAILABLE}: cannot read {path.name} ({e})") from None
    if bundle.path is None or doc.get("bundle_manifest_sha256") != _manifest_sha256(
        str(bundle.path)
    ):
        raise Unavailable(
            f"{UNAVAILABLE}: {path.name} was computed for another bundle (run `{COMMAND}`)"
        )
    return doc
