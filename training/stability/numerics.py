"""Numerical stability of NBRDF evaluation: float32 and float16 against float64.

Every library network is evaluated on a fixed direction set (edge cases: wi = wo, normal
incidence, exactly grazing theta = 90 degrees, mirror pairs, opposite grazing; plus random
pairs) in float64 (the reference), float32 (what torch, numpy and the GLSL shaders use) and
float16 (what a half-precision shader would do: inputs, weights and every intermediate rounded
to half). Reported per precision: NaN/Inf counts, and relative errors of f_r against float64
where f_r is not negligible (> 1e-4 of its max).
"""

from __future__ import annotations

import numpy as np

from training.conventions import directions_to_network_input, spherical_to_vector
from training.weights import NetworkWeights


def edge_case_directions() -> tuple[np.ndarray, np.ndarray, list[str]]:
    """(N, 3) wi, (N, 3) wo and labels of the hard cases."""
    wi, wo, kind = [], [], []
    z = np.array([0.0, 0.0, 1.0])
    for t in np.linspace(0, np.pi / 2, 31):
        for p in (0.0, 0.9, 2.3):
            v = spherical_to_vector(np.array(t), np.array(p))
            wi.append(v), wo.append(v), kind.append("wi = wo")
            m = v * np.array([-1, -1, 1])
            wi.append(v), wo.append(m), kind.append("mirror pair")
    for p in np.linspace(0, 2 * np.pi, 12, endpoint=False):
        g = spherical_to_vector(np.array(np.pi / 2), np.array(p))
        wi.append(g), wo.append(z), kind.append("theta_i = 90 deg")
        wi.append(z), wo.append(g), kind.append("theta_o = 90 deg")
        wi.append(g), wo.append(-g * np.array([1, 1, 0])), kind.append("opposite grazing")
    wi.append(z), wo.append(z), kind.append("normal incidence")
    return np.array(wi), np.array(wo), kind


def random_directions(n: int = 20000, seed: int = 0) -> tuple[np.ndarray, np.ndarray]:
    v = np.random.default_rng(seed).normal(size=(2, n, 3))
    v[..., 2] = np.abs(v[..., 2])
    v /= np.linalg.norm(v, axis=-1, keepdims=True)
    return v[0], v[1]


def evaluate_half(weights: NetworkWeights, x: np.ndarray) -> np.ndarray:
    """(N, 6) -> (N, 3) f_r as a half-precision ALU computes it: inputs, weights, every product
    and every partial sum rounded to float16 (pessimistic: no float32 accumulation)."""
    h = np.float16
    y = x.astype(h)
    for j, (w, b) in enumerate(weights.layers):
        w16 = w.astype(h)
        acc = np.broadcast_to(b.astype(h), (len(y), len(b))).copy()
        for i in range(w16.shape[1]):
            acc = (acc + (y[:, i : i + 1] * w16[None, :, i]).astype(h)).astype(h)
        y = np.maximum(acc, h(0)) if j < len(weights.layers) - 1 else acc
    with np.errstate(over="ignore"):
        return np.maximum(np.expm1(y), h(0)).astype(np.float64)


def precision_errors(weights: NetworkWeights, wi: np.ndarray, wo: np.ndarray) -> dict:
    """Errors of float32 and float16 evaluation against float64 on the given directions."""
    x64 = directions_to_network_input(wi, wo)
    with np.errstate(over="ignore"):
        ref = weights.evaluate(x64, dtype=np.float64)
        f32 = weights.evaluate(x64.astype(np.float32), dtype=np.float32).astype(np.float64)
    f16 = evaluate_half(weights, x64)
    scale = np.nanmax(np.abs(ref)) if np.isfinite(ref).any() else 1.0
    keep = np.abs(ref) > 1e-4 * scale
    out = {
        "n": int(len(wi)),
        "reference_nonfinite": int(np.sum(~np.isfinite(ref))),
        "reference_max": float(np.nanmax(ref)),
    }
    for name, val in (("float32", f32), ("float16", f16)):
        rel = np.abs(val - ref)[keep] / np.abs(ref)[keep]
        out[name] = {
            "nonfinite": int(np.sum(~np.isfinite(val))),
            "rel_err_p50": float(np.nanmedian(rel)) if rel.size else 0.0,
            "rel_err_p99": float(np.nanpercentile(rel, 99)) if rel.size else 0.0,
            "rel_err_max": float(np.nanmax(rel)) if rel.size else 0.0,
        }
    return out
