"""Energy check of flat NBRDFs in numpy: directional albedo by a fixed quadrature rule, and the
physical-plausibility flags of ``Bundle.flags`` / ``clamp_latents`` (no torch, no GL).

Directional albedo a(wi) = integral over the upper hemisphere of f_r(wi, wo) cos(theta_o) d wo.
Each incidence theta_i has one fixed rule a ~ sum_j w_j f_r(wi, wo_j), built once (cached):

- directions: 1024 cosine-weighted wo, plus 196 half-vectors h from each of four Blinn-Phong
  lobes about the normal, p(h) = (e + 1) / (2 pi) cos^e(theta_h) with e = 10, 100, 1000, 10000,
  and wo = 2 (wi.h) h - wi (the mirror direction of wi about h); 1808 directions per incidence.
  Each set is a Fibonacci lattice on the unit square (point i: (i + s) / n, frac(i / golden +
  t)) with a seeded shift (s, t), mapped to the sphere as usual.
- weights: defensive mixture importance sampling with the balance heuristic,
  w_j = cos(theta_o,j) / (N p_mix(wo_j)), p_mix = sum_k (n_k / N) p_k(wo), p_k of a lobe in wo
  being p(h) / (4 wi.h) and of the cosine set cos(theta_o) / pi. The cosine set keeps p_mix > 0
  where f_r cos may be (the estimate is unbiased over the shifts); wo below the horizon (f_r = 0
  there) are dropped.

Why: the lobes put samples where glossy NBRDFs have their energy (near the mirror direction),
which the 4096 jittered cosine-weighted directions of the plain cosine estimator
(``training.autoencoder.albedo``) miss, and the lattice spreads the cosine set more evenly than
jittered strata. Measured against ``REFERENCE_RULES`` (``python -m benchmarks energy``; numbers in
docs/server.md), with 44% of the network evaluations: max |a - a_ref| over incidences and
channels, worst material, 0.0093 over the 159 released library materials (cosine estimator
0.59) and 0.0008 over the bundle's decoded materials (0.026); median 0.0003 / 0.00015 (0.011 /
0.0003). On some diffuse materials the cosine estimator is closer, by at most 0.0006.
The check flags a material non-physical when its weights or albedo are NaN/Inf, an albedo is
negative, or one exceeds 1 + ``ALBEDO_TOLERANCE``.
"""

from __future__ import annotations

import functools
import math

import numpy as np

from training.conventions import directions_to_network_input

ALBEDO_THETAS_DEG = (0.0, 30.0, 60.0, 80.0)
"""incident inclinations of the energy check"""
ALBEDO_TOLERANCE = 0.02
"""albedo above 1 + this counts as non-physical (the estimate's error is well below it)"""
RULE = ((None, 1024), (10.0, 196), (100.0, 196), (1000.0, 196), (10000.0, 196))
"""(Blinn-Phong exponent, or None for cosine-weighted; directions) per mixture component"""
SEED = 7

_GOLDEN = (1 + math.sqrt(5)) / 2


def lattice(n: int, rng: np.random.Generator) -> tuple[np.ndarray, np.ndarray]:
    """(u, v) of n points of a randomly shifted Fibonacci lattice on the unit square."""
    i = np.arange(n)
    s, t = rng.random(2)
    return (i + s) / n, (i / _GOLDEN + t) % 1.0


def _cosine(u: np.ndarray, v: np.ndarray) -> np.ndarray:
    r, phi = np.sqrt(u), 2 * np.pi * v
    return np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1 - u)], -1)


def _lobe_h(u: np.ndarray, v: np.ndarray, e: float) -> np.ndarray:
    c = u ** (1 / (e + 1))
    s, phi = np.sqrt(np.maximum(1 - c * c, 0.0)), 2 * np.pi * v
    return np.stack([s * np.cos(phi), s * np.sin(phi), c], -1)


def _pdf(wi: np.ndarray, wo: np.ndarray, e: float | None) -> np.ndarray:
    """Solid-angle pdf of wo under one mixture component."""
    if e is None:
        return np.maximum(wo[:, 2], 0.0) / np.pi
    h = wi + wo
    h /= np.linalg.norm(h, axis=-1, keepdims=True)
    cos_h = np.clip(h[:, 2], 0.0, 1.0)
    return (e + 1) / (2 * np.pi) * cos_h**e / np.maximum(4 * np.sum(wi * h, -1), 1e-12)


@functools.lru_cache(maxsize=32)
def quadrature(
    theta_deg: float, rule: tuple = RULE, seed: int = SEED
) -> tuple[np.ndarray, np.ndarray]:
    """The fixed rule of one incidence: network inputs x (M, 6) float32 and weights w (M,)
    float64 with a(wi) ~ w @ f_r(x) (module docstring). Read-only arrays."""
    rng = np.random.default_rng([seed, round(theta_deg * 1000)])
    t = math.radians(theta_deg)
    wi = np.array([math.sin(t), 0.0, math.cos(t)])
    parts = []
    for e, n in rule:
        u, v = lattice(n, rng)
        if e is None:
            parts.append(_cosine(u, v))
        else:
            h = _lobe_h(u, v, e)
            parts.append(2 * np.sum(wi * h, -1)[:, None] * h - wi)
    wo = np.concatenate(parts)
    total = len(wo)
    keep = wo[:, 2] > 1e-9
    wo = wo[keep] / np.linalg.norm(wo[keep], axis=-1, keepdims=True)
    p_mix = sum(n / total * _pdf(wi, wo, e) for e, n in rule)
    w = wo[:, 2] / (total * p_mix)
    x = directions_to_network_input(np.broadcast_to(wi, wo.shape).copy(), wo)
    x, w = x.astype(np.float32), w.astype(np.float64)
    x.setflags(write=False)
    w.setflags(write=False)
    return x, w


ROWS_PER_PRODUCT = 512
"""directions per matrix product: 512 x 21 x 21 stays under OpenBLAS's threading threshold (256k
multiply-adds), so every product runs on the calling thread; with OpenBLAS's 2 threads the check
took up to 15 ms instead of 0.7 ms on the shared 2-core machine (its threads spinning against
torch's OpenMP team and other processes)"""


def forward(flat: np.ndarray, x: np.ndarray, hidden: tuple[int, ...] = (21, 21)) -> np.ndarray:
    """(K, P) flat weights (documented order), x (M, 6) -> (K, M, 3) float32 f_r = max(exp(y) -
    1, 0) of each network (ReLU hidden layers), in numpy: 2-D products per material and per
    ``ROWS_PER_PRODUCT`` directions (numpy's stacked matmul does not use BLAS)."""
    flat = np.atleast_2d(np.asarray(flat, dtype=np.float32))
    widths = (6, *hidden, 3)
    n = sum(a * b + b for a, b in zip(widths[:-1], widths[1:]))
    if flat.shape[1] != n:
        raise ValueError(f"flat weights have {flat.shape[1]} values, hidden {hidden} needs {n}")
    x = np.ascontiguousarray(x, dtype=np.float32)
    out = np.empty((len(flat), len(x), widths[-1]), dtype=np.float32)
    for k, f in enumerate(flat):
        layers, pos = [], 0
        for n_in, n_out in zip(widths[:-1], widths[1:]):
            w = f[pos : pos + n_in * n_out].reshape(n_out, n_in)
            layers.append((w.T, f[pos + n_in * n_out : pos + n_in * n_out + n_out]))
            pos += n_in * n_out + n_out
        for start in range(0, len(x), ROWS_PER_PRODUCT):
            y = x[start : start + ROWS_PER_PRODUCT]
            for j, (wt, b) in enumerate(layers):
                y = y @ wt
                y += b
                if j < len(hidden):
                    np.maximum(y, 0.0, out=y)
            np.expm1(y, out=y)
            np.maximum(y, 0.0, out=out[k, start : start + ROWS_PER_PRODUCT])
    return out


def directional_albedo(
    flat: np.ndarray,
    thetas_deg: tuple[float, ...] = (0.0,),
    hidden: tuple[int, ...] = (21, 21),
    rule: tuple = RULE,
    seed: int = SEED,
) -> np.ndarray:
    """(K, P) flat weights -> (K, T, 3) directional albedo (linear RGB) at each theta_i."""
    flat = np.atleast_2d(np.asarray(flat, dtype=np.float32))
    rules = [quadrature(float(t), rule, seed) for t in thetas_deg]
    x = np.concatenate([q[0] for q in rules])
    f = forward(flat, x, hidden).astype(np.float64)  # (K, sum M, 3)
    out, pos = np.empty((len(flat), len(rules), 3)), 0
    for k, (_, w) in enumerate(rules):
        out[:, k] = np.einsum("m,kmc->kc", w, f[:, pos : pos + len(w)])
        pos += len(w)
    return out


def physical_check(flat: np.ndarray, hidden: tuple[int, ...] = (21, 21)) -> list[dict]:
    """(K, P) decoded weights -> per material {'nan', 'negative', 'max_albedo',
    'albedo_over_1', 'non_physical'} (the keys of ``training.autoencoder.albedo``'s check);
    NaN/Inf weights skip the albedo estimate."""
    flat = np.atleast_2d(np.asarray(flat, dtype=np.float32))
    finite = np.all(np.isfinite(flat), axis=-1)
    safe = np.where(finite[:, None], flat, 0.0)
    with np.errstate(all="ignore"):
        alb = directional_albedo(safe, ALBEDO_THETAS_DEG, hidden=hidden)  # (K, T, 3)
    out = []
    for k in range(len(flat)):
        a = alb[k]
        nan = (not finite[k]) or not np.all(np.isfinite(a))
        negative = bool(np.any(a < 0))
        max_albedo = float(np.nanmax(a)) if not nan else float("nan")
        over = (not nan) and max_albedo > 1 + ALBEDO_TOLERANCE
        out.append(
            {
                "nan": bool(nan),
                "negative": negative,
                "max_albedo": max_albedo,
                "albedo_over_1": bool(over),
                "non_physical": bool(nan or negative or over),
            }
        )
    return out


REFERENCE_RULES = (
    (((None, 256**2), (30.0, 256**2), (300.0, 256**2), (3000.0, 256**2)), 123),
    (((None, 192**2), *((float(e), 192**2) for e in (10, 100, 1000, 10000, 100000))), 555),
)
"""two independent high-count rules (262144 and 221184 directions, other lobes and seeds): the
reference of the accuracy measurement, and its own error estimate (their difference)"""


def accuracy(flat: np.ndarray, hidden: tuple[int, ...] = (21, 21)) -> dict:
    """Max |a - a_ref| over incidences and channels per material, for this module's rule and
    for the cosine estimator (4096 cosine-weighted directions, torch), against the mean of
    the two ``REFERENCE_RULES``; also the references' difference."""
    from training.autoencoder.albedo import directional_albedo as previous

    refs = []
    for rule, seed in REFERENCE_RULES:
        refs.append(
            np.concatenate(
                [directional_albedo(f[None], ALBEDO_THETAS_DEG, hidden, rule, seed) for f in flat]
            )
        )
    ref = (refs[0] + refs[1]) / 2

    def err(a: np.ndarray) -> np.ndarray:
        return np.abs(a - ref).max(axis=(1, 2))

    return {
        "reference_disagreement": np.abs(refs[0] - refs[1]).max(axis=(1, 2)),
        "this_rule": err(directional_albedo(flat, ALBEDO_THETAS_DEG, hidden)),
        "previous_4096_cosine": err(previous(flat, ALBEDO_THETAS_DEG, hidden=hidden)),
        "reference_max_albedo": ref.max(axis=(1, 2)),
    }
