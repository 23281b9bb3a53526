"""Server fixtures: an app on the real data folder (or the bundle only), a real EGL context,
a tmp SQLite database per module."""

from __future__ import annotations

import os
import warnings
from pathlib import Path

import pytest

from tests.support import data_dir_or_skip

REPO = Path(__file__).resolve().parents[2]
warnings.filterwarnings("ignore", message=".*httpx2.*")


# llvmpipe compiles the NBRDF shader in seconds: keep its disk cache (gitignored) as the
# Makefile does, so only the first run pays (the live servers inherit it).
os.environ.setdefault("MESA_SHADER_CACHE_DIR", str(REPO / ".mesa_cache"))


def make_settings(tmp: Path, **kw):
    from server.settings import Settings

    kw.setdefault("data_dir", data_dir_or_skip())
    return Settings(db_path=tmp / "saved.sqlite3", **kw)


@pytest.fixture(scope="module")
def settings(tmp_path_factory):
    return make_settings(tmp_path_factory.mktemp("server"))


@pytest.fixture(scope="module")
def client(settings):
    from fastapi.testclient import TestClient

    from server.main import create_app

    app = create_app(settings)
    with TestClient(app) as c:
        yield c
        renders = app.state.renders
        if renders.available:  # the GL context saw no error during the module
            assert renders._pool.submit(renders.renderer.check).result() == "GL_NO_ERROR"


@pytest.fixture
def need_bundle(client):
    """Skip when the autoencoder bundle is not in this checkout."""
    if client.app.state.catalog.bundle is None:
        pytest.skip("no autoencoder bundle (training/default_bundle) in this checkout")
    return client.app.state.catalog.bundle
