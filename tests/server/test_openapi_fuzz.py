"""Schemathesis fuzz of the OpenAPI schema (in process, real app, real GL context): no request
makes a 5xx, and every error is JSON. Bounded: a few examples per operation, renders <= 48 px.

Schemathesis runs the app's lifespan itself (kept until the module ends)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
import schemathesis
from conftest import REPO
from hypothesis import HealthCheck, settings

DATA = REPO / "data"
if not (DATA / "nbrdf" / "merl").is_dir():
    pytest.skip(f"fetched data not found at {DATA}", allow_module_level=True)


UNAVAILABLE = ("no autoencoder bundle loaded", "importance sampling is not available")


def _app():
    from server.main import create_app
    from server.settings import Settings

    tmp = Path(tempfile.mkdtemp(prefix="nbrdf-fuzz-"))
    return create_app(Settings(data_dir=DATA, db_path=tmp / "saved.sqlite3", max_render_size=48))


schema = schemathesis.openapi.from_asgi("/openapi.json", _app())


@pytest.fixture(scope="module", autouse=True)
def _stop_lifespan():
    yield
    from schemathesis.python.asgi import shutdown_lifespans

    shutdown_lifespans()  # closes the database and the GL context


@schema.parametrize()
@settings(
    max_examples=int(os.environ.get("NBRDF_FUZZ_EXAMPLES", "6")),
    deadline=None,
    derandomize=True,
    suppress_health_check=list(HealthCheck),
)
def test_no_server_errors_and_errors_are_json(case):
    response = case.call()
    if response.status_code == 503:  # only a part that is not loaded in this checkout
        assert any(m in response.text for m in UNAVAILABLE), response.text
        return
    assert response.status_code < 500, (case.method, case.path, response.text[:500])
    if response.status_code >= 400:
        assert response.headers["content-type"][0].startswith("application/json")
        assert "detail" in response.json()
