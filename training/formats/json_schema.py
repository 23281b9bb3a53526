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

DRAFT = nbrdf_json.DRAFT
MAX_WIDTH = nbrdf_json.MAX_WIDTH
"""largest hidden width the reader accepts"""


def nbrdf_document() -> dict[str, Any]:
    """The schema of a version-1 ``.nbrdf.json`` document (built beside its reader, which
    validates documents with it: ``training.formats.nbrdf_json.document_schema``)."""
    return nbrdf_json.document_schema()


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
