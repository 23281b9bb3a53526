"""The project format ``.nbrdf.json``, version 1.

Exactly::

    {"format": "nbrdf", "version": 1, "name": str, "source": str,
     "input": "hd6" | "hd6-aniso", "hidden": [21, 21], "output": "expm1_relu",
     "layers": [{"weight": [[...]], "bias": [...]}, ...]}

``layers`` input to output; ``weight`` is row-major (out x in), as in torch: y = W x + b.
``input`` "hd6": (h, d) with phi_h = 0; "hd6-aniso": h keeps phi_h (``training.conventions``).
Hidden layers use ReLU; ``output`` "expm1_relu" is f_r = max(exp(x) - 1, 0), linear RGB,
without the cosine. Values are float32 written with enough digits to round-trip exactly.

Reading validates the document with its published JSON Schema first
(``document_schema``, published as ``docs/schemas/nbrdf.schema.json``; the
first problem found, as one line), then checks what a schema cannot say: the layer count
``len(hidden) + 1``, rectangular arrays whose shapes chain 6 -> hidden... -> 3 and match
``hidden``, integer literals in ``hidden``, and finite values within float32 range.
"""

from __future__ import annotations

import itertools
import json
import os
from functools import lru_cache
from typing import Any

import numpy as np

from training.formats.errors import FormatError, atomic_write_text, read_bounded
from training.messages import quoted
from training.weights import NetworkWeights, WeightsError

FORMAT = "nbrdf"
VERSION = 1
KEYS = {"format", "version", "name", "source", "input", "hidden", "output", "layers"}
MAX_BYTES = 64 * 1024 * 1024
MAX_WIDTH = 4096
"""largest hidden width the reader accepts"""
DRAFT = "https://json-schema.org/draft/2020-12/schema"


def _f32_list(a: np.ndarray) -> list:
    # float(np.float32) -> the shortest repr that round-trips the float32 through float64
    return [_f32_list(r) for r in a] if a.ndim > 1 else [float(v) for v in a]


def to_document(weights: NetworkWeights) -> dict[str, Any]:
    """NetworkWeights -> the version-1 JSON document (a dict)."""
    return {
        "format": FORMAT,
        "version": VERSION,
        "name": weights.name,
        "source": weights.source,
        "input": weights.input_kind,
        "hidden": list(weights.hidden),
        "output": "expm1_relu",
        "layers": [{"weight": _f32_list(w), "bias": _f32_list(b)} for w, b in weights.layers],
    }


def document_schema() -> dict[str, Any]:
    """The JSON Schema (draft 2020-12) of a version-1 document, published as
    ``docs/schemas/nbrdf.schema.json`` by ``nbrdf schemas`` (``training.formats.json_schema``)."""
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
        "required": sorted(KEYS),
        "additionalProperties": False,
        "properties": {
            "format": {"const": FORMAT},
            "version": {"const": VERSION},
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


_NUMBER_ITEMS = {"type": "number"}
_ARTICLE = {"array": "an array", "object": "an object", "integer": "an integer"}


@lru_cache(maxsize=1)
def schema_validator():
    """A Draft 2020-12 validator of the published ``.nbrdf.json`` schema. Its ``items`` keyword
    takes a shortcut for the weight arrays: an array of JSON numbers checked against
    ``{"type": "number"}`` yields no error without a descent per number (the answer the
    standard keyword gives, about 40 times faster on a 675-weight document); any other array
    goes through the standard keyword, which reports each bad item."""
    import jsonschema
    from jsonschema import validators

    base = jsonschema.Draft202012Validator
    standard_items = base.VALIDATORS["items"]

    def items(validator, sub, instance, schema):
        if (
            sub == _NUMBER_ITEMS
            and type(instance) is list
            and all(type(v) is float or type(v) is int for v in instance)
        ):
            return
        yield from standard_items(validator, sub, instance, schema)

    cls = validators.extend(base, {"items": items})
    return cls(document_schema())


def _location(path) -> str:
    """A JSON path as ``"layers"[0]["weight"]``; the document itself is "top level"."""
    parts = list(path)
    if not parts:
        return "top level"
    return "".join(f"[{p}]" if isinstance(p, int) else f'"{p}"' for p in parts[:1]) + "".join(
        f"[{p}]" if isinstance(p, int) else f"[{json.dumps(p)}]" for p in parts[1:]
    )


def schema_problem(error) -> str:
    """One line for a ``jsonschema.ValidationError``: where, and what is wrong, quoting at most
    a short prefix of the value (``training.messages.quoted``)."""
    where, kind, want, got = (
        _location(error.absolute_path),
        error.validator,
        error.validator_value,
        error.instance,
    )
    inside = "" if not error.absolute_path else f" in {where}"
    if kind == "required":
        return f"missing keys {sorted(k for k in want if k not in got)}{inside}"
    if kind == "additionalProperties":
        known = error.schema.get("properties", {})
        return f"unknown keys {quoted(sorted(k for k in got if k not in known))}{inside}"
    if kind == "const" and list(error.absolute_path) == ["version"]:
        return f'unsupported "version" {quoted(got)} (this reader knows {want})'
    if kind == "const":
        return f"{where} must be {json.dumps(want)}, got {quoted(got)}"
    if kind == "enum":
        return f"{where} must be {' or '.join(json.dumps(v) for v in want)}, got {quoted(got)}"
    if kind == "type":
        if not error.absolute_path and want == "object":
            return "top level must be a JSON object"
        return f"{where} must be {_ARTICLE.get(want, 'a ' + str(want))}, got {quoted(got)}"
    if kind in ("minimum", "maximum"):
        bound = "at least" if kind == "minimum" else "at most"
        return f"{where} must be {bound} {want}, got {quoted(got)}"
    if kind == "minItems":
        return f"{where} must have at least {want} items, got {len(got)}"
    return f"{where}: {quoted(error.message, 120)}"


def from_document(doc: Any, where: str = "<document>") -> NetworkWeights:
    """Validate a version-1 document (its JSON Schema, then the shapes and values: the module
    docstring) and return its weights; FormatError names the problem."""
    from jsonschema.exceptions import best_match

    def bad(problem: str) -> FormatError:
        return FormatError(where, problem)

    # the first errors are the top-level ones (the schema's keywords come before "properties")
    error = best_match(itertools.islice(schema_validator().iter_errors(doc), 64))
    if error is not None:
        raise bad(schema_problem(error))
    hidden = doc["hidden"]
    if not all(type(h) is int for h in hidden):  # the schema's "integer" also takes 21.0
        raise bad(f'"hidden" must be a list of integer literals, got {quoted(hidden)}')
    layers = doc["layers"]
    if len(layers) != len(hidden) + 1:
        raise bad(f'"layers" must hold {len(hidden) + 1} layers for hidden {quoted(hidden)}')
    parsed = []
    for j, layer in enumerate(layers):
        try:
            w = np.asarray(layer["weight"], dtype=np.float64)
            b = np.asarray(layer["bias"], dtype=np.float64)
        except (TypeError, ValueError) as e:
            raise bad(
                f"layer {j}: weight/bias are not rectangular arrays of numbers ({quoted(str(e))})"
            ) from e
        both = np.concatenate([w.ravel(), b.ravel()])
        if np.any(np.abs(both[np.isfinite(both)]) > np.finfo(np.float32).max):
            raise bad(f"layer {j}: values overflow float32")
        parsed.append((w.astype(np.float32), b.astype(np.float32)))
    try:
        weights = NetworkWeights(
            parsed, anisotropic=doc["input"] == "hd6-aniso", name=doc["name"], source=doc["source"]
        )
    except WeightsError as e:
        raise bad(str(e)) from e
    if list(weights.hidden) != hidden:
        raise bad(
            f'"hidden" {quoted(hidden)} does not match the layer shapes '
            f"{quoted(list(weights.hidden))}"
        )
    return weights


def dumps(weights: NetworkWeights) -> str:
    return json.dumps(to_document(weights), separators=(",", ":"))


def write(weights: NetworkWeights, path: str | os.PathLike) -> None:
    """Atomic write of a ``.nbrdf.json`` file."""
    atomic_write_text(path, dumps(weights) + "\n")


def _reject_constant(name: str) -> float:
    raise ValueError(f"non-finite number {name}")


def loads(text: str | bytes, where: str = "<string>") -> NetworkWeights:
    try:
        doc = json.loads(text, parse_constant=_reject_constant)
    except (ValueError, UnicodeDecodeError) as e:
        raise FormatError(where, f"not valid JSON ({e})") from e
    except RecursionError:
        raise FormatError(where, "not a weights document (JSON nested too deeply)") from None
    return from_document(doc, where)


def read(path: str | os.PathLike) -> NetworkWeights:
    return loads(read_bounded(path, MAX_BYTES), str(path))
