"""Training-direction samplers (conventions of ``training.conventions``).

``rusinkiewicz`` (the paper's "adaptive" sampling): theta_h, theta_d uniform in [0, pi/2),
phi_d uniform in [0, 2 pi) (both reciprocal halves), phi_h = 0 for isotropic fits and uniform
in [0, 2 pi) for anisotropic ones. Uniform angles crowd samples near the specular direction
(small theta_h), where measured lobes live. ``hemisphere``: wi and wo independently uniform in
solid angle on the upper hemisphere (the paper's "uniform sampling" of Table 1). ``mixed``:
half of the pairs from each (our variant: the diffuse haze far from the lobe gets more samples).

Pairs with a direction at or below the horizon (cos <= 1e-4) are rejected and redrawn, so
every sampler returns exactly ``n`` valid pairs.
"""

from __future__ import annotations

import math
from typing import Literal, get_args

import numpy as np

from training.conventions import angles_to_directions

Sampling = Literal["rusinkiewicz", "hemisphere", "mixed"]
"""a training-direction sampler (the module docstring)"""
SAMPLINGS: tuple[Sampling, ...] = get_args(Sampling)
MIN_COS = 1e-4


def _rusinkiewicz(n: int, rng: np.random.Generator, anisotropic: bool):
    th = rng.uniform(0.0, math.pi / 2, n)
    td = rng.uniform(0.0, math.pi / 2, n)
    pd = rng.uniform(0.0, 2 * math.pi, n)
    ph = rng.uniform(0.0, 2 * math.pi, n) if anisotropic else np.zeros(n)
    return angles_to_directions(th, ph, td, pd)


def _uniform_hemisphere(n: int, rng: np.random.Generator) -> np.ndarray:
    z = rng.uniform(0.0, 1.0, n)
    phi = rng.uniform(0.0, 2 * math.pi, n)
    r = np.sqrt(np.clip(1 - z * z, 0, None))
    return np.stack([r * np.cos(phi), r * np.sin(phi), z], -1)


def _hemisphere(n: int, rng: np.random.Generator, anisotropic: bool):
    return _uniform_hemisphere(n, rng), _uniform_hemisphere(n, rng)


def sample_directions(
    n: int, sampling: Sampling = "rusinkiewicz", seed: int = 0, anisotropic: bool = False
) -> tuple[np.ndarray, np.ndarray]:
    """``n`` direction pairs (wi (n, 3), wo (n, 3)) float64, both above the horizon."""
    if sampling not in SAMPLINGS:
        raise ValueError(f"unknown sampling {sampling!r}; choose one of {', '.join(SAMPLINGS)}")
    if n < 1:
        raise ValueError(f"number of samples must be >= 1, got {n}")
    if sampling == "mixed":
        a = sample_directions(n - n // 2, "rusinkiewicz", seed, anisotropic)
        b = sample_directions(n // 2, "hemisphere", seed + 17, anisotropic)
        return np.concatenate([a[0], b[0]]), np.concatenate([a[1], b[1]])
    draw = _rusinkiewicz if sampling == "rusinkiewicz" else _hemisphere
    rng = np.random.default_rng(seed)
    wis, wos, have = [], [], 0
    while have < n:
        m = int((n - have) * 2.3) + 64
        wi, wo = draw(m, rng, anisotropic)
        ok = (wi[:, 2] > MIN_COS) & (wo[:, 2] > MIN_COS)
        wis.append(wi[ok])
        wos.append(wo[ok])
        have += int(ok.sum())
    return np.concatenate(wis)[:n], np.concatenate(wos)[:n]
