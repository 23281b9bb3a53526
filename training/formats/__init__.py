"""Readers and writers of NBRDF weights and BRDF data.

Weights (``training.weights.NetworkWeights``): ``.nbrdf.json`` (project format, version 1),
``.nbrdf.bin`` (browser binary), ``.h5`` (released Keras files), npy (Mitsuba 0.6 plugin).
BRDF data: MERL ``.binary`` (``merl``), RGL ``.bsdf`` (``rgl``).
Every reader raises ``FormatError`` naming the file and the problem; every writer is atomic.
"""

from __future__ import annotations

import os
from pathlib import Path

from training.formats import browser_bin, keras_h5, nbrdf_json
from training.formats.errors import FormatError
from training.weights import NetworkWeights

WEIGHT_SUFFIXES = {
    ".nbrdf.json": "json",
    ".json": "json",
    ".nbrdf.bin": "bin",
    ".bin": "bin",
    ".h5": "h5",
}


def weight_format(path: str | os.PathLike) -> str:
    name = Path(path).name.lower()
    for suffix, kind in WEIGHT_SUFFIXES.items():
        if name.endswith(suffix):
            return kind
    raise FormatError(path, f"unknown weights format (expected one of {sorted(WEIGHT_SUFFIXES)})")


def load_weights(path: str | os.PathLike) -> NetworkWeights:
    """Read NBRDF weights from .nbrdf.json, .nbrdf.bin or .h5, by suffix."""
    kind = weight_format(path)
    if kind == "json":
        return nbrdf_json.read(path)
    if kind == "bin":
        return browser_bin.read(path)
    return keras_h5.read(path, source=f"released Keras h5 {Path(path).name}")


def save_weights(weights: NetworkWeights, path: str | os.PathLike) -> None:
    """Write NBRDF weights as .nbrdf.json, .nbrdf.bin or .h5, by suffix (atomic)."""
    kind = weight_format(path)
    {"json": nbrdf_json.write, "bin": browser_bin.write, "h5": keras_h5.write}[kind](weights, path)


__all__ = ["FormatError", "load_weights", "save_weights", "weight_format"]
