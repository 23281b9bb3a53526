"""Shared fixtures: the read-only shared data, a fetched data dir, released weights, a real
``nbrdf serve`` on a free loopback port (``live_server``)."""

from __future__ import annotations

import os
import zipfile
from pathlib import Path

import pytest

from tests.support import LiveServer

REPO = Path(__file__).resolve().parents[1]
SHARED_DATA = Path(os.environ.get("NBRDF_SHARED_DATA", REPO.parent / "shared" / "data"))


def shared_or_skip() -> Path:
    if not (SHARED_DATA / "nbrdf-pretrained").is_dir():
        pytest.skip(f"shared data not found at {SHARED_DATA}")
    return SHARED_DATA


@pytest.fixture(scope="session")
def shared_data() -> Path:
    """The read-only shared data folder (skips the test when absent)."""
    return shared_or_skip()


@pytest.fixture(scope="session")
def released_dir(tmp_path_factory) -> Path:
    """The released MERL/RGL/Nielsen h5 files, extracted from the shared zips into a tmp dir."""
    src = shared_or_skip() / "nbrdf-pretrained"
    out = tmp_path_factory.mktemp("released")
    for z in sorted(src.glob("*.zip")):
        with zipfile.ZipFile(z) as zf:
            for m in zf.namelist():
                if m.endswith(".h5") and "/npy/" not in m:
                    (out / Path(m).name).write_bytes(zf.read(m))
    return out


@pytest.fixture(scope="session")
def blue_acrylic(released_dir):
    from training.formats import keras_h5

    return keras_h5.read(released_dir / "blue-acrylic.h5")


@pytest.fixture
def live_server(tmp_path):
    """Factory: ``live_server(db_path=None, **env)`` -> started LiveServer; all stopped after."""
    started: list[LiveServer] = []

    def start(db_path: Path | None = None, **env: str) -> LiveServer:
        srv = LiveServer(db_path or tmp_path / "saved.sqlite3", tmp_path / "server.log", **env)
        started.append(srv)
        return srv

    yield start
    for srv in started:
        srv.stop()
