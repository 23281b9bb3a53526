"""The sample scene of the LOD table: the autoencoder's test split (MERL materials; the
reference is the released 675-weight network, the teacher) and the RGL measurements in
``data/rgl-measured`` (the reference is the measured ``.bsdf`` ground truth; the teacher is the
released network of the same material)."""

from __future__ import annotations

import json
import os
from dataclasses import dataclass
from pathlib import Path


@dataclass(frozen=True)
class SceneMaterial:
    name: str
    """library name of the material (its released network is the teacher)"""
    reference: str
    """SOURCE scored against: the library name itself (the teacher) or a ``.bsdf`` path"""

    @property
    def reference_kind(self) -> str:
        return "rgl-measured" if self.reference.endswith(".bsdf") else "teacher"


def split_test_names() -> list[str]:
    from training.paths import BUNDLE_DIR

    return list(json.loads((Path(BUNDLE_DIR) / "split.json").read_text())["test"])


def sample_scene(data_dir: str | os.PathLike | None = None) -> list[SceneMaterial]:
    """The measured RGL materials with a released network, then the 20 test-split materials."""
    from training.data import default_data_dir
    from training.library import Library

    data_dir = Path(data_dir or default_data_dir())
    lib = set(Library(data_dir).names())
    out = []
    for p in sorted((data_dir / "rgl-measured").glob("*.bsdf")):
        name = p.name[: -len(".bsdf")]
        if name in lib:
            out.append(SceneMaterial(name, str(p)))
    return out + [SceneMaterial(n, n) for n in split_test_names() if n in lib]
