"""Where a fit's outputs go, checked before any work (no torch import: the CLI checks first)."""

from __future__ import annotations

import os
from pathlib import Path

from training.fit.config import FitConfig

REPORT_SUFFIX = ".fit.json"


def report_path(out: str | os.PathLike) -> Path:
    """``x.nbrdf.json`` / ``x.nbrdf.bin`` / ``x.h5`` -> ``x.fit.json`` beside it."""
    out = Path(out)
    name = out.name
    for suffix in (".nbrdf.json", ".nbrdf.bin", ".json", ".bin", ".h5"):
        if name.lower().endswith(suffix):
            name = name[: -len(suffix)]
            break
    return out.with_name(name + REPORT_SUFFIX)


def check_output(out: str | os.PathLike, cfg: FitConfig, folder: bool = False) -> None:
    """Fail before any work where the outputs could not be written: an unknown suffix, an
    anisotropic fit bound for ``.h5`` (the Keras layout cannot record the input kind, so it
    would load as isotropic), or a place that is not writable (``check_writable``: a folder in
    the way, read-only, full). ``folder``: ``out`` stands for files in a folder to be made."""
    from training.formats import weight_format
    from training.formats.errors import check_writable

    if weight_format(out) == "h5" and cfg.anisotropic:
        raise ValueError(f"{out}: .h5 cannot mark a network as anisotropic; use .nbrdf.json")
    if folder:
        check_writable(Path(out).parent, folder=True)
    else:
        check_writable(out)
        check_writable(report_path(out))
