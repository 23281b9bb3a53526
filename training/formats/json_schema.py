"""JSON Schemas (draft 2020-12) of the project's two JSON documents, built from the constants
of their readers: the ``.nbrdf.json`` weights document (``training.formats.nbrdf_json``) and the
importance-sampling document (``training.importance.schema``). ``nbrdf schemas`` writes them to
``docs/schemas/`` (``--check`` fails when the committed files differ).

A schema says what a document looks like; the readers also check what a schema cannot: that
the layer shapes chain from 6 inputs to 3 outputs and match ``hidden``, and the float32 range.
"""

from __future__ import annotations

import json
from typing import Any

from training.formats import nbrdf_json

DRAFT = "https://json-schema.org/draft/2020-12/schema"
MAX_WIDTH = 4096
"""largest hidden width the reader accepts"""


def nbrdf_document() -> dict[str, Any]:
    """The schema of a version-1 ``.nbrdf.json`` document."""
    number = {"type": "number"}
    layer = {
        "type": "object",
        "required": ["weight", "bias"],
        "additionalProperties": False,
        "properties": {
            "weight": {
                "description": "row-major (out x in): y = W x + b",
                "type": "array",
                "minItems": 1,
                "items": {"type": "array", "minItems": 1, "items": number},
            },
            "bias": {"type": "array", "minItems": 1, "items": number},
        },
    }
    return {
        "$schema": DRAFT,
        "$id": "nbrdf/1",
        "title": "NBRDF weights (.nbrdf.json, version 1)",
        "description": "An MLP BRDF: input 'hd6' (Cartesian half and difference vectors, "
        "phi_h = 0) or 'hd6-aniso' (phi_h kept), ReLU hidden layers, output "
        "f_r = max(exp(x) - 1, 0) in linear RGB without the cosine.",
        "type": "object",
        "required": sorted(nbrdf_json.KEYS),
        "additionalProperties": False,
        "properties": {
            "format": {"const": nbrdf_json.FORMAT},
            "version": {"const": nbrdf_json.VERSION},
            "name": {"type": "string"},
            "source": {"type": "string"},
            "input": {"enum": ["hd6", "hd6-aniso"]},
            "hidden": {
                "type": "array",
                "items": {"type": "integer", "minimum": 1, "maximum": MAX_WIDTH},
            },
            "output": {"const": "expm1_relu"},
            "layers": {
                "description": "input to output: len(hidden) + 1 layers",
                "type": "array",
                "minItems": 1,
                "items": layer,
            },
        },
    }


def importance_sampling_document() -> dict[str, Any]:
    """The schema of the importance-sampling parameters document."""
    from training.importance.schema import JSON_SCHEMA

    return JSON_SCHEMA


SCHEMAS = {
    "nbrdf.schema.json": nbrdf_document,
    "importance-sampling.schema.json": importance_sampling_document,
}
"""file name in docs/schemas -> the function that builds it"""


def dumps(schema: dict[str, Any]) -> str:
    return json.dumps(schema, indent=1, sort_keys=False) + "\n"
