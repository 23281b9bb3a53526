"""The published JSON Schemas (docs/schemas/) are those the code builds, and they accept real
documents and refuse what the readers refuse."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path

import jsonschema
import pytest

from training.formats import nbrdf_json
from training.formats.json_schema import importance_sampling_document, nbrdf_document
from training.importance.schema import make_document

NBRDF = str(Path(sys.executable).with_name("nbrdf"))


def test_committed_schemas_are_up_to_date():
    r = subprocess.run([NBRDF, "schemas", "--check"], capture_output=True, text=True)
    assert r.returncode == 0, r.stderr


def test_weights_schema_accepts_real_documents(blue_acrylic):
    jsonschema.Draft202012Validator.check_schema(nbrdf_document())
    doc = json.loads(nbrdf_json.dumps(blue_acrylic))
    jsonschema.validate(doc, nbrdf_document())


@pytest.mark.parametrize(
    "change",
    [
        lambda d: d.update(format="other"),
        lambda d: d.update(version=2),
        lambda d: d.update(extra=1),
        lambda d: d.pop("layers"),
        lambda d: d.update(input="hd5"),
        lambda d: d["layers"][0].update(weight="x"),
        lambda d: d.update(hidden=[0, 21]),
    ],
)
def test_weights_schema_refuses_what_the_reader_refuses(blue_acrylic, change):
    doc = json.loads(nbrdf_json.dumps(blue_acrylic))
    change(doc)
    with pytest.raises(jsonschema.ValidationError):
        jsonschema.validate(doc, nbrdf_document())
    with pytest.raises(ValueError):
        nbrdf_json.from_document(doc)


def test_sampling_schema_accepts_made_documents():
    jsonschema.Draft202012Validator.check_schema(importance_sampling_document())
    for model, params in (
        ("phong", {"exponent": 20.0, "weight": 0.5}),
        ("ggx", {"alpha": 0.2, "weight": 0.4}),
    ):
        jsonschema.validate(
            make_document(model, params, "fitted", "x"), importance_sampling_document()
        )
