"""Open any BRDF source named on the command line as a ``training.brdf.BRDF``.

A SOURCE is one of: a MERL ``.binary`` table, an RGL ``.bsdf`` measurement, NBRDF weights
(``.h5`` released Keras file, ``.nbrdf.json``, ``.nbrdf.bin``; refit from a teacher network), an
analytic spec such as ``ggx:alpha=0.1,kd=0.2/0.1/0.05,ks=0.8`` (``training.analytic``), or the
name of a library material (its released network). Files win over specs and names.
"""

from __future__ import annotations

import hashlib
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any, Literal

import numpy as np

from training.brdf import BRDF
from training.formats.errors import FormatError
from training.messages import quoted

WEIGHT_ENDINGS = (".h5", ".nbrdf.json", ".nbrdf.bin", ".json", ".bin")
SourceKind = Literal["merl", "rgl", "nbrdf", "analytic", "library"]
"""what a SOURCE string named: a MERL table, an RGL measurement, NBRDF weights, an analytic
spec, a library material"""


@dataclass
class Source:
    """An opened SOURCE: the BRDF, what kind it is, and a fingerprint of the input."""

    brdf: BRDF
    """``fr(wi (N, 3), wo (N, 3)) -> (N, 3)`` numpy, ``name``, ``anisotropic``"""
    kind: SourceKind
    """'merl' | 'rgl' | 'nbrdf' | 'analytic' | 'library'"""
    spec: str
    """the SOURCE string as given"""
    sha256: str
    """of the file's bytes (of the spec string for analytic models)"""
    name: str


def sha256_of(path: str | os.PathLike) -> str:
    h = hashlib.sha256()
    with open(path, "rb") as f:
        for block in iter(lambda: f.read(1 << 20), b""):
            h.update(block)
    return h.hexdigest()


class _NumpyFr:
    """Adapter: any ``fr`` that may return torch -> float64 numpy (N, 3)."""

    def __init__(self, brdf: Any, name: str):
        self._brdf, self.name = brdf, name
        self.anisotropic = bool(getattr(brdf, "anisotropic", False))

    def fr(self, wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
        return np.asarray(self._brdf.fr(np.asarray(wi), np.asarray(wo)), dtype=np.float64)


def open_source(spec: str, data_dir: str | os.PathLike | None = None) -> Source:
    """SOURCE string -> ``Source``; FormatError / ValueError / KeyError naming the problem."""
    spec = str(spec)
    path = Path(spec)
    low = path.name.lower()
    if path.is_dir():
        raise FormatError(path, "is a folder, expected a BRDF file")
    if path.is_file():
        stem = path.name.split(".")[0]
        if low.endswith(".binary"):
            from training.formats import merl

            table = merl.read(path)
            return Source(table, "merl", spec, sha256_of(path), stem)
        if low.endswith(".bsdf"):
            from training.formats.rgl import RGLMeasured

            return Source(RGLMeasured(path), "rgl", spec, sha256_of(path), stem)
        if low.endswith(WEIGHT_ENDINGS):
            from training.formats import load_weights

            w = load_weights(path)
            return Source(_NumpyFr(w, stem), "nbrdf", spec, sha256_of(path), stem)
        raise FormatError(
            path, "unknown BRDF source type (expected .binary, .bsdf, .h5, .nbrdf.json, .nbrdf.bin)"
        )
    from training.analytic import MODELS, parse_spec

    model = spec.split(":", 1)[0].strip().lower()
    if model in MODELS:
        brdf = parse_spec(spec)
        digest = hashlib.sha256(brdf.spec().encode()).hexdigest()
        return Source(_NumpyFr(brdf, brdf.spec()), "analytic", spec, digest, model)
    if low.endswith((".binary", ".bsdf", *WEIGHT_ENDINGS)) or "/" in spec:
        raise FileNotFoundError(f"{quoted(spec)}: no such file")
    if ":" in spec:
        parse_spec(spec)  # raises the parser's "unknown BRDF model" message
    from training.library import Library

    material = Library(data_dir).get(spec)
    w = material.load()
    return Source(_NumpyFr(w, spec), "library", spec, sha256_of(material.path), spec)
