"""The published JSON Schemas reject what the hand checks reject.

``.nbrdf.json``: every malformed document of ``test_formats`` is refused by the reader; the
schema refuses those a schema can express, and accepts those only the reader's own checks
catch (layer count, shapes that chain, rectangular arrays). Importance sampling: the
schema (per-model required parameters and ranges) refuses each case ``validate_document``
rejects."""

from __future__ import annotations

import copy
import json

import jsonschema
import pytest
from test_formats import test_json_rejects_malformed_documents

from training.formats import FormatError, nbrdf_json
from training.formats.json_schema import importance_sampling_document, nbrdf_document
from training.importance.schema import make_document, validate_document

MALFORMED = next(
    m.args[1] for m in test_json_rejects_malformed_documents.pytestmark if m.name == "parametrize"
)
"""(mutate, message) pairs of ``test_formats.test_json_rejects_malformed_documents``"""
ONLY_THE_READER = (
    "does not match the layer shapes",
    "inputs, expected 21",
    "bias has 21 values",
    "not rectangular",
    "bias has 2 values",
    '"layers"',  # hidden [21] with 3 layers: the count len(hidden) + 1
)
"""what a JSON Schema cannot say: the reader's own checks"""


@pytest.mark.parametrize("mutate,message", MALFORMED, ids=[m for _, m in MALFORMED])
def test_nbrdf_schema_rejects_what_the_reader_rejects(blue_acrylic, mutate, message):
    doc = json.loads(nbrdf_json.dumps(blue_acrylic))
    mutate(doc)
    with pytest.raises(FormatError, match=message) as info:
        nbrdf_json.from_document(doc, "x.nbrdf.json")
    line = str(info.value)
    assert "\n" not in line and line.startswith("x.nbrdf.json: ") and len(line) < 200
    valid = jsonschema.Draft202012Validator(nbrdf_document()).is_valid(doc)
    assert valid == (message in ONLY_THE_READER), f"schema says valid={valid}"


def test_reader_uses_the_schema_and_quotes_short(blue_acrylic):
    doc = nbrdf_json.to_document(blue_acrylic)
    doc["layers"][1]["bias"][4] = "x" * 1000
    with pytest.raises(FormatError) as info:
        nbrdf_json.from_document(doc, "q.json")
    assert str(info.value).startswith('q.json: "layers"[1]["bias"][4] must be a number, got')
    assert len(str(info.value)) < 150
    doc = nbrdf_json.to_document(blue_acrylic)
    doc["hidden"] = [21.0, 21]  # an integer to JSON Schema, not to the reader
    assert jsonschema.Draft202012Validator(nbrdf_document()).is_valid(doc)
    with pytest.raises(FormatError, match="integer literals"):
        nbrdf_json.from_document(doc)
    for bad in ([], "text", None):
        with pytest.raises(FormatError, match="top level must be a JSON object"):
            nbrdf_json.from_document(bad)


def _sampling(model: str) -> dict:
    params = {"phong": {"exponent": 20.0, "weight": 0.5}, "ggx": {"alpha": 0.2, "weight": 0.4}}
    return make_document(model, params[model], "fitted", "x")


def _change(model, fn):
    def make():
        doc = copy.deepcopy(_sampling(model))
        fn(doc)
        return doc

    return make


SAMPLING_BAD = [
    pytest.param(lambda: [1, 2], id="not-an-object"),
    pytest.param(_change("phong", lambda d: d.pop("pdf")), id="missing-pdf"),
    pytest.param(_change("phong", lambda d: d.update(schema="other/1")), id="schema-id"),
    pytest.param(_change("phong", lambda d: d.update(model="beckmann")), id="model"),
    pytest.param(_change("phong", lambda d: d["parameters"].update(weight="0.5")), id="str"),
    pytest.param(_change("phong", lambda d: d["parameters"].update(weight=-0.1)), id="w<0"),
    pytest.param(_change("phong", lambda d: d["parameters"].update(exponent=-1.0)), id="n<0"),
    pytest.param(_change("ggx", lambda d: d["parameters"].update(alpha=1.5)), id="alpha>1"),
    pytest.param(_change("ggx", lambda d: d["parameters"].pop("weight")), id="no-weight"),
    pytest.param(_change("phong", lambda d: d["parameters"].pop("exponent")), id="no-exponent"),
    pytest.param(_change("ggx", lambda d: d["parameters"].pop("alpha")), id="no-alpha"),
    pytest.param(_change("phong", lambda d: d["parameters"].update(weight=0.995)), id="w>0.99"),
    pytest.param(_change("phong", lambda d: d["parameters"].update(exponent=2e5)), id="n>1e5"),
    pytest.param(_change("ggx", lambda d: d["parameters"].update(alpha=5e-4)), id="alpha<1e-3"),
]


@pytest.mark.parametrize("make", SAMPLING_BAD)
def test_sampling_schema_rejects_what_validate_document_rejects(make):
    doc = make()
    with pytest.raises(ValueError):
        validate_document(doc)
    assert not jsonschema.Draft202012Validator(importance_sampling_document()).is_valid(doc)


def test_sampling_schema_and_validator_accept_made_documents():
    for model in ("phong", "ggx"):
        doc = _sampling(model)
        validate_document(doc)
        jsonschema.validate(doc, importance_sampling_document())
