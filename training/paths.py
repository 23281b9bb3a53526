"""Where things are: the one place that resolves the repository, the data folder, the shipped
bundle, the autoencoder split and the level-of-detail data.

Package data (``BUNDLE_DIR``, ``LOD_DIR``) sits inside ``training`` and is installed with it;
``REPO`` is the checkout holding the package (the browser app ``web/`` and the default data
folder live there).
"""

from __future__ import annotations

import os
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent
REPO = PACKAGE.parent
"""the checkout: ``training/``, ``server/``, ``web/``, ``data/`` side by side"""
BUNDLE_DIR = PACKAGE / "default_bundle"
"""the shipped autoencoder bundle (``training.bundle``)"""
SPLIT_FILE = BUNDLE_DIR / "split.json"
"""the fixed 80/20 MERL split of the autoencoder (``training.autoencoder.data``)"""
LOD_DIR = PACKAGE / "default_lod"
"""the shipped level-of-detail data: candidate table, distilled weights, cost models, charts
(``training.lod``)"""
WEB_DIR = REPO / "web"
"""the browser app served at ``/``"""


def default_data_dir() -> Path:
    """``$NBRDF_DATA_DIR`` if set, else ``<repo>/data`` (fetched by ``nbrdf data fetch``)."""
    env = os.environ.get("NBRDF_DATA_DIR")
    return Path(env).expanduser() if env else REPO / "data"


def default_results_dir() -> Path:
    """Where the evaluation commands (``bench-ae``, ``ae-*``, ``stability``, ``is-convergence``)
    write JSON + PNG: ``$NBRDF_RESULTS_DIR`` if set, else ``./results``. ``python -m
    benchmarks`` sets it to the lab's results folder."""
    env = os.environ.get("NBRDF_RESULTS_DIR")
    return Path(env).expanduser() if env else Path("results")
