"""The project format ``.nbrdf.json``, version 1.

Exactly::

    {"format": "nbrdf", "version": 1, "name": str, "source": str,
     "input": "hd6" | "hd6-aniso", "hidden": [21, 21], "output": "expm1_relu",
     "layers": [{"weight": [[...]], "bias": [...]}, ...]}

``layers`` input to output; ``weight`` is row-major (out x in), as in torch: y = W x + b.
``input`` "hd6": (h, d) with phi_h = 0; "hd6-aniso": h keeps phi_h (``training.conventions``).
Hidden layers use ReLU; ``output`` "expm1_relu" is f_r = max(exp(x) - 1, 0), linear RGB,
without the cosine. Values are float32 written with enough digits to round-trip exactly.
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from training.formats.errors import FormatError, atomic_write_text
from training.messages import quoted
from training.weights import NetworkWeights, WeightsError

FORMAT = "nbrdf"
VERSION = 1
KEYS = {"format", "version", "name", "source", "input", "hidden", "output", "layers"}
MAX_BYTES = 64 * 1024 * 1024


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


def from_document(doc: Any, where: str = "<document>") -> NetworkWeights:
    """Validate a version-1 document and return its weights; FormatError names the problem."""

    def bad(problem: str) -> FormatError:
        return FormatError(where, problem)

    if not isinstance(doc, dict):
        raise bad("top level must be a JSON object")
    missing = KEYS - doc.keys()
    if missing:
        raise bad(f"missing keys {sorted(missing)}")
    extra = doc.keys() - KEYS
    if extra:
        raise bad(f"unknown keys {sorted(extra)}")
    if doc["format"] != FORMAT:
        raise bad(f'"format" must be "nbrdf", got {quoted(doc["format"])}')
    if doc["version"] != VERSION or isinstance(doc["version"], bool):
        raise bad(f'unsupported "version" {quoted(doc["version"])} (this reader knows 1)')
    if doc["input"] not in ("hd6", "hd6-aniso"):
        raise bad(f'"input" must be "hd6" or "hd6-aniso", got {quoted(doc["input"])}')
    if doc["output"] != "expm1_relu":
        raise bad(f'"output" must be "expm1_relu", got {quoted(doc["output"])}')
    for key in ("name", "source"):
        if not isinstance(doc[key], str):
            raise bad(f'"{key}" must be a string')
    hidden = doc["hidden"]
    if not (
        isinstance(hidden, list)
        and all(isinstance(h, int) and not isinstance(h, bool) and 0 < h <= 4096 for h in hidden)
    ):
        raise bad('"hidden" must be a list of positive integers')
    layers = doc["layers"]
    if not isinstance(layers, list) or len(layers) != len(hidden) + 1:
        raise bad(f'"layers" must be a list of {len(hidden) + 1} layers for hidden {hidden}')
    parsed = []
    for j, layer in enumerate(layers):
        if not isinstance(layer, dict) or set(layer) != {"weight", "bias"}:
            raise bad(f'layer {j} must be an object with exactly "weight" and "bias"')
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
        raise bad(f'"hidden" {hidden} does not match the layer shapes {list(weights.hidden)}')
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
    try:
        size = os.path.getsize(path)
        if size > MAX_BYTES:
            raise FormatError(path, f"file is {size} bytes, more than {MAX_BYTES} allowed")
        with open(path, "rb") as f:
            return loads(f.read(), str(path))
    except OSError as e:
        raise FormatError(path, f"cannot read ({e.strerror or e})") from e
