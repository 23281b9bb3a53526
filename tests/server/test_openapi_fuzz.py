"""Schemathesis fuzz of the OpenAPI schema (in process, real app, real GL context) with all of
its checks: status codes, content types, response bodies and headers as documented, 405 with
``Allow`` for undocumented methods, schema-invalid requests rejected, schema-valid ones
accepted, no 5xx. Bounded: a few examples per operation (``NBRDF_FUZZ_EXAMPLES``).

Two of Schemathesis' checks are replaced by stricter local ones:
- ``not_a_server_error``: a 503 is allowed, for a part that is not loaded in this checkout;
- ``positive_data_acceptance``: a schema-valid request may get a 422 only for what a schema
  cannot say (``INEXPRESSIBLE``: a weights document that makes no network, an analytic spec,
  material= together with analytic= in a query).

Schemathesis runs the app's lifespan itself (kept until the module ends)."""

from __future__ import annotations

import os
import tempfile
from pathlib import Path

import pytest
import schemathesis
from conftest import REPO
from hypothesis import HealthCheck, settings
from schemathesis.checks import not_a_server_error
from schemathesis.specs.openapi.checks import positive_data_acceptance

DATA = REPO / "data"
if not (DATA / "nbrdf" / "merl").is_dir():
    pytest.skip(f"fetched data not found at {DATA}", allow_module_level=True)


UNAVAILABLE = ("no autoencoder bundle loaded", "importance sampling is not available")
INEXPRESSIBLE = ("invalid weights: ", "analytic=", "give exactly one of material= or analytic=")
"""how the 422 answers to schema-valid requests begin, where the schema cannot say it"""
RENDER_SIZE = 256
"""``NBRDF_MAX_RENDER_SIZE`` of the fuzzed app: the default size (256) must be within it"""


def _app():
    from server.main import create_app
    from server.settings import Settings

    tmp = Path(tempfile.mkdtemp(prefix="nbrdf-fuzz-"))
    return create_app(
        Settings(data_dir=DATA, db_path=tmp / "saved.sqlite3", max_render_size=RENDER_SIZE)
    )


schema = schemathesis.openapi.from_asgi("/openapi.json", _app())


@pytest.fixture(scope="module", autouse=True)
def _stop_lifespan():
    yield
    from schemathesis.python.asgi import shutdown_lifespans

    shutdown_lifespans()  # closes the database and the GL context


def _positive(case) -> bool:
    return case.meta is not None and case.meta.generation.mode.is_positive


@schema.parametrize()
@settings(
    max_examples=int(os.environ.get("NBRDF_FUZZ_EXAMPLES", "6")),
    deadline=None,
    derandomize=True,
    suppress_health_check=list(HealthCheck),
)
def test_every_answer_conforms_to_the_schema(case):
    response = case.call_and_validate(
        excluded_checks=[not_a_server_error, positive_data_acceptance]
    )
    if response.status_code < 400:
        return
    where = (case.method, case.path, case.path_parameters, case.query, response.text[:500])
    if response.status_code == 503:  # only a part that is not loaded in this checkout
        assert any(m in response.text for m in UNAVAILABLE), where
        return
    assert response.status_code < 500, where
    assert response.headers["content-type"][0].startswith("application/json"), where
    detail = response.json()["detail"]
    if _positive(case) and response.status_code not in (404, 405, 409):
        assert response.status_code == 422, where
        assert isinstance(detail, str) and detail.startswith(INEXPRESSIBLE), where
