"""Loading the autoencoder bundle (``training.bundle``) without making it a hard requirement:
the server runs (materials from the data, no decode) when the bundle is absent or broken."""

from __future__ import annotations

import logging
from dataclasses import dataclass
from pathlib import Path
from typing import Any

log = logging.getLogger("nbrdf.server")


@dataclass
class BundleState:
    bundle: Any | None
    """a ``training.bundle.Bundle`` or None"""
    path: str | None
    error: str | None
    """why no bundle is loaded"""


def load_bundle_state(path: Path | None) -> BundleState:
    try:
        from training import bundle as bundle_mod
    except ImportError as e:
        return BundleState(None, None, f"training.bundle is not available ({e})")
    where = path if path is not None else getattr(bundle_mod, "BUNDLE_DIR", None)
    try:
        b = bundle_mod.load_bundle(path)
    except Exception as e:  # a missing or corrupted bundle must not stop the server
        log.warning("no autoencoder bundle loaded from %s: %s", where, e)
        return BundleState(None, str(where), f"{type(e).__name__}: {e}")
    return BundleState(b, str(where), None)
