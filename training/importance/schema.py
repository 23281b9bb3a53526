"""The sampling-parameters document a renderer can use without this project.

Example (``sampling_parameters("gold-metallic-paint", "phong")``)::

    {"schema": "nbrdf-importance-sampling/1", "model": "phong",
     "parameters": {"exponent": 27.2, "weight": 0.71},
     "source": "fitted", "material": "gold-metallic-paint", "frame": "...", "pdf": "...",
     "sampling": "...", "ranges": {...}, "flags": {...}}

Frame: the local shading frame of ``training.conventions`` (n = +z; wo towards the viewer,
given; wi towards the light, sampled; both point away from the surface). pdfs are solid-angle
densities over the whole sphere; samples below the horizon carry zero BRDF.
"""

from __future__ import annotations

import functools
import math

from training.importance.samplers import ALPHA_RANGE, EXPONENT_RANGE, W_MAX
from training.messages import quoted

SCHEMA_ID = "nbrdf-importance-sampling/1"
FRAME = (
    "local shading frame: normal n = +z, tangent +x, bitangent +y (right-handed); wo points "
    "towards the viewer (given, wo.z > 0), wi towards the light (sampled); both unit vectors "
    "pointing away from the surface; pdf is a solid-angle density (1/sr) over the whole sphere; "
    "the estimator is f_r(wi, wo) wi.z L(wi) / pdf(wi), zero where wi.z <= 0"
)
PDF = {
    "phong": (
        "pdf(wi) = w * (n + 1) * |h.z|^n / (8 pi |wo.h|) + (1 - w) * max(wi.z, 0) / pi, "
        "h = normalize(wi + wo), n = exponent, w = weight"
    ),
    "ggx": (
        "pdf(wi) = w * D(h) / (2 (wo.z + sqrt(a^2 + (1 - a^2) wo.z^2))) * [h.z > 0] "
        "+ (1 - w) * max(wi.z, 0) / pi, h = normalize(wi + wo), "
        "D(h) = a^2 / (pi (h.z^2 (a^2 - 1) + 1)^2), a = alpha, w = weight "
        "(GGX distribution of visible normals, Heitz 2018)"
    ),
}
SAMPLING = {
    "phong": (
        "u0, u1, u2 uniform in [0, 1): if u0 < w: cos t = u1^(1/(n+1)), p = 2 pi u2, "
        "h = (sin t cos p, sin t sin p, cos t), wi = 2 (wo.h) h - wo; else wi = cosine-weighted "
        "(sqrt(u1) cos(2 pi u2), sqrt(u1) sin(2 pi u2), sqrt(1 - u1))"
    ),
    "ggx": (
        "u0, u1, u2 uniform in [0, 1): if u0 < w: h = visible normal of GGX(alpha) for wo "
        "(Heitz 2018, 'Sampling the GGX distribution of visible normals', with (u1, u2)), "
        "wi = 2 (wo.h) h - wo; else wi = cosine-weighted as for phong"
    ),
}
PARAMETER_NAMES = {"phong": ("exponent", "weight"), "ggx": ("alpha", "weight")}
RANGES = {
    "phong": {"exponent": list(EXPONENT_RANGE), "weight": [0.0, W_MAX]},
    "ggx": {"alpha": list(ALPHA_RANGE), "weight": [0.0, W_MAX]},
}

JSON_SCHEMA = {
    "$schema": "https://json-schema.org/draft/2020-12/schema",
    "$id": SCHEMA_ID,
    "title": "NBRDF importance-sampling parameters",
    "type": "object",
    "required": ["schema", "model", "parameters", "source", "frame", "pdf", "sampling"],
    "properties": {
        "schema": {"const": SCHEMA_ID},
        "model": {"enum": ["phong", "ggx"]},
        "parameters": {
            "type": "object",
            "properties": {
                "exponent": {"type": "number", "minimum": 0},
                "alpha": {"type": "number", "exclusiveMinimum": 0, "maximum": 1},
                "weight": {"type": "number", "minimum": 0, "maximum": 1},
            },
            "required": ["weight"],
        },
        "source": {"enum": ["fitted", "predicted"]},
        "material": {"type": ["string", "null"]},
        "frame": {"type": "string"},
        "pdf": {"type": "string"},
        "sampling": {"type": "string"},
        "ranges": {"type": "object"},
        "flags": {"type": "object"},
    },
    "allOf": [
        {
            "if": {"properties": {"model": {"const": model}}, "required": ["model"]},
            "then": {
                "properties": {
                    "parameters": {
                        "required": list(names),
                        "properties": {
                            name: {
                                "type": "number",
                                "minimum": RANGES[model][name][0],
                                "maximum": RANGES[model][name][1],
                            }
                            for name in names
                        },
                    }
                }
            },
        }
        for model, names in PARAMETER_NAMES.items()
    ],
}
"""the published schema (docs/schemas/importance-sampling.schema.json): per model, the
parameters it needs and their ranges (``RANGES``)"""


def make_document(
    model: str, params: dict, source: str, material: str | None = None, flags: dict | None = None
) -> dict:
    """A schema document for ``params`` of ``model`` ('phong' | 'ggx')."""
    if model not in PDF:
        raise ValueError(f"unknown sampling model {model!r}; expected 'phong' or 'ggx'")
    doc = {
        "schema": SCHEMA_ID,
        "model": model,
        "parameters": {k: float(params[k]) for k in PARAMETER_NAMES[model]},
        "source": source,
        "material": material,
        "frame": FRAME,
        "pdf": PDF[model],
        "sampling": SAMPLING[model],
        "ranges": RANGES[model],
    }
    if flags is not None:
        doc["flags"] = flags
    validate_document(doc)
    return doc


@functools.lru_cache(maxsize=1)
def _validator():
    import jsonschema

    return jsonschema.Draft202012Validator(JSON_SCHEMA)


def validate_document(doc: dict) -> None:
    """Raise ValueError naming the first problem of a sampling document: its JSON Schema
    (``JSON_SCHEMA``), then what a schema cannot say (finite numbers, not booleans)."""
    from jsonschema.exceptions import best_match

    if not isinstance(doc, dict):
        raise ValueError("sampling document must be a JSON object")
    error = best_match(_validator().iter_errors(doc))
    if error is not None:
        where = "/".join(str(p) for p in error.absolute_path) or "top level"
        raise ValueError(f"sampling document: {where}: {quoted(error.message, 120)}")
    for name in PARAMETER_NAMES[doc["model"]]:
        value = doc["parameters"][name]
        if isinstance(value, bool) or not math.isfinite(value):
            raise ValueError(f"parameter {name!r} must be a finite number, got {quoted(value)}")
