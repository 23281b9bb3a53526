"""Golden vectors of the MLP forward pass, the reference every implementation is tested against
(torch, numpy, the server's GLSL through moderngl, the browser's WebGL2 and JS).

The file ``golden_vectors.json`` holds fixed weights (a ``.nbrdf.json`` version-1 document made
from a seeded generator) and direction pairs, with the expected network input (6), raw output
(3) and f_r (3), computed in float64 from the float32 weights. Cases cover normal incidence,
wi = wo, exactly grazing directions, mirror (specular) pairs, below-horizon pairs (f_r = 0) and
random pairs. Regenerate with ``nbrdf vectors``; CI runs ``nbrdf vectors --check``.
"""

from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from training.conventions import directions_to_network_input, normalize, spherical_to_vector
from training.formats import nbrdf_json
from training.weights import NetworkWeights

GOLDEN_PATH = Path(__file__).with_name("golden_vectors.json")
SEED = 20211


def golden_weights() -> NetworkWeights:
    """Seeded 6-21-21-3 weights whose outputs span clamped (raw < 0) to bright (f_r ~ 10)."""
    rng = np.random.default_rng(SEED)
    layers = []
    for n_in, n_out in ((6, 21), (21, 21), (21, 3)):
        w = rng.normal(0, np.sqrt(2.0 / n_in), (n_out, n_in))
        b = rng.normal(0, 0.1, n_out)
        layers.append((w.astype(np.float32), b.astype(np.float32)))
    return NetworkWeights(layers, name="golden", source=f"nbrdf vectors (numpy seed {SEED})")


def golden_directions() -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(N, 3) wi, (N, 3) wo, N labels; N >= 256."""
    wi, wo, kind = [], [], []

    def add(a, b, label):
        wi.append(np.asarray(a, float))
        wo.append(np.asarray(b, float))
        kind.append(label)

    z = [0.0, 0.0, 1.0]
    add(z, z, "normal incidence, wi = wo")
    for t in (0.2, 0.6, 1.0, 1.4, np.pi / 2):
        for p in (0.0, 1.0, -2.5):
            v = spherical_to_vector(np.array(t), np.array(p))
            add(v, v, "wi = wo")
            add(v, normalize(v * [-1, -1, 1]), "mirror pair (specular peak)")
    for p in (0.0, 0.5, np.pi / 2, 2.0, np.pi):
        g = spherical_to_vector(np.array(np.pi / 2), np.array(p))  # exactly grazing
        add(g, z, "grazing wi, normal wo")
        add(z, g, "normal wi, grazing wo")
        add(g, spherical_to_vector(np.array(np.pi / 2), np.array(p + 2.0)), "both grazing")
    add([1.0, 0, 0], [-1.0, 0, 0], "opposite grazing (h undefined: h = n)")
    add([0.6, 0, 0.8], [0.0, 0.6, -0.8], "wo below the horizon")
    add([0.0, 0.6, -0.8], [0.6, 0, 0.8], "wi below the horizon")
    rng = np.random.default_rng(SEED + 1)
    while len(kind) < 300:
        v = rng.normal(size=(2, 3))
        v[:, 2] = np.abs(v[:, 2])
        v /= np.linalg.norm(v, axis=1, keepdims=True)
        add(v[0], v[1], "random")
    return np.array(wi), np.array(wo), kind


def make() -> dict:
    weights = golden_weights()
    wi, wo, kind = golden_directions()
    x = directions_to_network_input(wi, wo)
    raw = weights.raw(x, dtype=np.float64)
    valid = (wi[:, 2] > 0) & (wo[:, 2] > 0)
    fr = np.maximum(np.expm1(raw), 0) * valid[:, None]
    cases = [
        {
            "kind": k,
            "wi": [float(v) for v in wi[i]],
            "wo": [float(v) for v in wo[i]],
            "input": [float(v) for v in x[i]],
            "raw": [float(v) for v in raw[i]],
            "fr": [float(v) for v in fr[i]],
            "upper_hemisphere": bool(valid[i]),
        }
        for i, k in enumerate(kind)
    ]
    return {
        "description": "Golden vectors of the NBRDF MLP forward pass; see training/golden.py. "
        "input = (h, d) per training/conventions.py; raw = last layer output; "
        "fr = max(expm1(raw), 0), 0 below the horizon. Expected values are float64.",
        "command": "nbrdf vectors",
        "nbrdf": nbrdf_json.to_document(weights),
        "cases": cases,
    }


def dumps(doc: dict) -> str:
    return json.dumps(doc, indent=1) + "\n"


def differences(new: object, old: object, rtol: float = 1e-12, where: str = "") -> list[str]:
    """Where ``old`` (the committed document) differs from ``new`` (made now): keys, lengths,
    strings, booleans exactly; numbers to ``rtol`` relative (1e-15 absolute near 0), since
    another numpy release may round the float64 forward pass differently in the last bit."""
    if isinstance(new, dict) and isinstance(old, dict):
        if new.keys() != old.keys():
            return [f"{where or '/'}: keys {sorted(old)} != {sorted(new)}"]
        return [d for k in new for d in differences(new[k], old[k], rtol, f"{where}/{k}")]
    if isinstance(new, list) and isinstance(old, list):
        if len(new) != len(old):
            return [f"{where}: length {len(old)} != {len(new)}"]
        return [
            d
            for i, (a, b) in enumerate(zip(new, old))
            for d in differences(a, b, rtol, f"{where}/{i}")
        ]
    numbers = (int, float)
    if (
        isinstance(new, numbers)
        and isinstance(old, numbers)
        and not isinstance(new, bool)
        and not isinstance(old, bool)
    ):
        if abs(new - old) <= max(rtol * max(abs(new), abs(old)), 1e-15):
            return []
        return [f"{where}: {old!r} != {new!r}"]
    return [] if new == old and type(new) is type(old) else [f"{where}: {old!r} != {new!r}"]


def load() -> dict:
    return json.loads(GOLDEN_PATH.read_text())
