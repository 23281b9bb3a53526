"""Named directions in the autoencoder's latent space: principal axes and attribute directions.

Units. A step of one unit along a unit direction d moves a latent by ``scale`` = sqrt(d^T S d),
S the covariance of ``Bundle.latent_distribution``: one standard deviation of the (augmented)
training latents along d. For a principal axis (eigenvector of S) that is sqrt(eigenvalue).

Attributes, measured on a decoded network (flat weights, numpy, ``measure``), with
wi at 45 degrees incidence (phi 0), luminance = mean of the linear RGB channels:

- glossiness = log10(pi f(wi, mirror) / a45 + 0.001): how far the value at the mirror direction
  of wi stands above a Lambertian of the same directional albedo a45 (0 = Lambertian).
- brightness = log10(a0 + 0.001), a0 the directional albedo at normal incidence.
- metallic = 1 - pi f_d / a45, f_d the smallest of f at three off-specular directions
  (retro-reflection theta_o 45, phi_o 0; theta_o 60, phi_o +-90; half-vector 43-45 degrees
  from the normal): the share of the albedo that is not in a diffuse floor (0 = all diffuse,
  1 = all in the specular lobe, as in a metal).

Albedos by the energy check's quadrature (``training.energy.directional_albedo``), luminance
clamped at 1e-4 where it divides. Each attribute direction is fitted on the TRAINING split
only: a ridge regression of the standardised attributes on the centred latents gives the
gradient rows W (3, 32) of a linear attribute model; the direction of attribute k is the
smallest step in the Mahalanobis metric of S that changes attribute k by one and the other two
by nothing under that model, d_k = S W^T (W S W^T)^-1 e_k, normalised. The ridge strength is
chosen from ``RIDGES`` by leave-one-out over the training materials (``validate``): the one with
the best worst case over the three attributes of the share moving the right way and the share
whose other two attributes move less than the target (normalised by the library's spread).

``python -m training.latent_axes`` writes ``default_latent_axes.json`` (package data) with the
command and the sha256 of the bundle's manifest.json; ``load_axes`` reads it.
"""

from __future__ import annotations

import json
import math
import sys
from pathlib import Path

import numpy as np

from training.conventions import directions_to_network_input
from training.energy import directional_albedo, forward

ATTRIBUTES = ("glossiness", "brightness", "metallic")
DEFINITIONS = {
    "glossiness": "log10(pi f(wi, mirror) / a45 + 0.001), wi at 45 degrees, a45 the directional "
    "albedo at 45 degrees, luminance = mean RGB: the mirror value over a Lambertian's",
    "brightness": "log10(a0 + 0.001), a0 the directional albedo at normal incidence, mean RGB",
    "metallic": "1 - pi f_d / a45, f_d the smallest mean-RGB value at three off-specular "
    "directions for wi at 45 degrees: the share of the albedo above the diffuse floor",
}
INCIDENCE_DEG = 45.0
N_PRINCIPAL = 8
RIDGES = (0.01, 0.1, 1.0)
"""ridge strengths tried (times the number of materials, on standardised attributes)"""
STEP = 1.5
"""units of the acceptance test: each material is moved by -STEP and +STEP"""
AXES_PATH = Path(__file__).resolve().parent / "default_latent_axes.json"
COMMAND = "python -m training.latent_axes"


def _dir(theta_deg: float, phi_deg: float) -> np.ndarray:
    t, p = math.radians(theta_deg), math.radians(phi_deg)
    return np.array([math.sin(t) * math.cos(p), math.sin(t) * math.sin(p), math.cos(t)])


_WI = _dir(INCIDENCE_DEG, 0.0)
_PROBES = np.stack([_dir(INCIDENCE_DEG, 180.0), _dir(45.0, 0.0), _dir(60.0, 90.0), _dir(60.0, -90)])
"""mirror direction of wi, then the three off-specular directions of f_d"""
_X = directions_to_network_input(np.broadcast_to(_WI, _PROBES.shape).copy(), _PROBES)
_X = _X.astype(np.float32)  # (4, 6) network inputs


def measure(flat: np.ndarray) -> np.ndarray:
    """(K, 675) flat weights -> (K, 3) attributes (glossiness, brightness, metallic)."""
    flat = np.atleast_2d(np.asarray(flat, dtype=np.float32))
    f = forward(flat, _X).astype(np.float64).mean(-1)  # (K, 4) luminance
    alb = directional_albedo(flat, (0.0, INCIDENCE_DEG)).mean(-1)  # (K, 2)
    a45 = np.maximum(alb[:, 1], 1e-4)
    gloss = np.log10(np.pi * f[:, 0] / a45 + 1e-3)
    bright = np.log10(np.maximum(alb[:, 0], 0.0) + 1e-3)
    metal = 1 - np.pi * f[:, 1:].min(1) / a45
    return np.stack([gloss, bright, metal], 1)


def principal_axes(cov: np.ndarray, n: int = N_PRINCIPAL) -> tuple[np.ndarray, np.ndarray]:
    """(D, D) covariance -> (n, D) unit eigenvectors by decreasing variance (sign: largest
    component positive), (n,) scales sqrt(eigenvalue)."""
    vals, vecs = np.linalg.eigh((cov + cov.T) / 2)
    order = np.argsort(vals)[::-1][:n]
    v = vecs[:, order].T  # (n, D)
    v *= np.sign(v[np.arange(n), np.argmax(np.abs(v), 1)])[:, None]
    return v, np.sqrt(np.clip(vals[order], 0, None))


def scales(dirs: np.ndarray, cov: np.ndarray) -> np.ndarray:
    """(A, D) unit directions -> (A,) latent length of one unit (std of S along each)."""
    return np.sqrt(np.einsum("ad,de,ae->a", dirs, cov, dirs))


def fit_directions(latents: np.ndarray, attrs: np.ndarray, cov: np.ndarray, ridge: float):
    """(N, D) latents, (N, A) attributes -> (A, D) unit directions (module docstring)."""
    zc = latents - latents.mean(0)
    yc = (attrs - attrs.mean(0)) / attrs.std(0)
    lhs = zc.T @ zc + ridge * len(zc) * np.eye(zc.shape[1])
    w = np.linalg.solve(lhs, zc.T @ yc).T  # (A, D) gradient of each standardised attribute
    d = (cov @ w.T @ np.linalg.inv(w @ cov @ w.T)).T  # (A, D): W d_k = e_k, smallest in S^-1
    return d / np.linalg.norm(d, axis=1, keepdims=True)


def stepped(bundle, latents: np.ndarray, dirs: np.ndarray, cov: np.ndarray, units: float = STEP):
    """Attributes of each latent moved along each direction: (K, A dirs, 3 steps -u 0 +u, A)."""
    z = np.asarray(latents, dtype=np.float64)
    off = units * scales(dirs, cov)[:, None] * dirs  # (A, D)
    steps = np.stack([z[:, None] - off[None], np.repeat(z[:, None], len(dirs), 1),
                      z[:, None] + off[None]], 2)  # fmt: skip  # (K, A, 3, D)
    flat = bundle.decode(steps.reshape(-1, z.shape[1]).astype(np.float32))
    return measure(flat).reshape(*steps.shape[:3], -1)


def summarise(values: np.ndarray, spread: np.ndarray) -> list[dict]:
    """``stepped`` output, (A,) library std -> per attribute direction: share of materials
    moving the target the right way at both steps, share whose other attributes change less
    than the target (normalised), medians of the normalised change (+u minus -u)."""
    change = (values[:, :, 2] - values[:, :, 0]) / spread  # (K, A dirs, A)
    out = []
    for k, name in enumerate(ATTRIBUTES):
        v = values[:, k, :, k]
        others = np.delete(change[:, k], k, axis=1)  # (K, A - 1)
        less = np.all(np.abs(others) < change[:, k, k : k + 1], 1)
        out.append(
            {
                "attribute": name,
                "right_way": float(np.mean((v[:, 2] > v[:, 1]) & (v[:, 1] > v[:, 0]))),
                "others_move_less": float(np.mean(less)),
                "median_change": {n: float(np.median(change[:, k, j]))
                                  for j, n in enumerate(ATTRIBUTES)},
                "median_abs_change": {n: float(np.median(np.abs(change[:, k, j])))
                                      for j, n in enumerate(ATTRIBUTES)},
            }
        )  # fmt: skip
    return out


def validate(bundle, latents, attrs, cov, ridge: float, spread) -> list[dict]:
    """Leave-one-out over the training latents: ``summarise`` of each material moved along the
    directions fitted without it."""
    vals = []
    for i in range(len(latents)):
        keep = np.arange(len(latents)) != i
        d = fit_directions(latents[keep], attrs[keep], cov, ridge)
        vals.append(stepped(bundle, latents[i : i + 1], d, cov)[0])
    return summarise(np.stack(vals), spread)


def _worst(summary: list[dict]) -> float:
    return min(min(s["right_way"], s["others_move_less"]) for s in summary)


def compute(bundle, ridges: tuple[float, ...] = RIDGES) -> dict:
    """The axes document of a bundle (``default_latent_axes.json``)."""
    from training.bundle import sha256_file

    mean, cov = bundle.latent_distribution()
    train = [m for m in bundle.materials if m.split == "train"]
    z = np.stack([m.latent for m in train]).astype(np.float64)
    attrs = measure(bundle.decode(z.astype(np.float32)))
    spread = measure(bundle.decode(np.stack([m.latent for m in bundle.materials]))).std(0)
    loo = {r: validate(bundle, z, attrs, cov, r, spread) for r in ridges}
    ridge = max(ridges, key=lambda r: _worst(loo[r]))
    dirs = fit_directions(z, attrs, cov, ridge)
    vecs, sd = principal_axes(cov)
    total = float(np.trace(cov))
    return {
        "format": "nbrdf-latent-axes",
        "version": 1,
        "command": COMMAND,
        "bundle_manifest_sha256": sha256_file(Path(bundle.path) / "manifest.json"),
        "latent_dim": int(bundle.latent_dim),
        "mean": mean.tolist(),
        "units": "one unit = one standard deviation of the training latents along the axis "
        "(latent change = units * scale * vector)",
        "principal": [
            {
                "name": f"pc{i + 1}",
                "vector": v.tolist(),
                "scale": float(s),
                "variance_fraction": float(s * s / total),
            }
            for i, (v, s) in enumerate(zip(vecs, sd))
        ],
        "attributes": [
            {
                "name": n,
                "vector": d.tolist(),
                "scale": float(s),
                "definition": DEFINITIONS[n],
                "library_std": float(spread[k]),
                "training_mean": float(attrs[:, k].mean()),
                "training_std": float(attrs[:, k].std()),
            }
            for k, (n, d, s) in enumerate(zip(ATTRIBUTES, dirs, scales(dirs, cov)))
        ],
        "fit": {
            "split": "train",
            "materials": len(train),
            "method": "ridge of standardised attributes on latents; d_k = S W^T (W S W^T)^-1 e_k",
            "ridge": ridge,
            "leave_one_out": {str(r): loo[r] for r in ridges},
            "step_units": STEP,
        },
    }


def load_axes(path: Path = AXES_PATH) -> dict:
    """The shipped axes document."""
    return json.loads(Path(path).read_text())


def main(argv: list[str] | None = None) -> int:
    import argparse

    from training.bundle import load_bundle

    ap = argparse.ArgumentParser(prog=COMMAND, description="write the latent axes document")
    ap.add_argument("--bundle", type=Path, default=None, help="bundle folder (default: shipped)")
    ap.add_argument("--out", type=Path, default=AXES_PATH)
    args = ap.parse_args(argv)
    doc = compute(load_bundle(args.bundle))
    args.out.write_text(json.dumps(doc, indent=1) + "\n")
    for s in doc["fit"]["leave_one_out"][str(doc["fit"]["ridge"])]:
        print(f"{s['attribute']:11s} right way {s['right_way']:.2f}  others less "
              f"{s['others_move_less']:.2f}  (training leave-one-out)")  # fmt: skip
    print(f"ridge {doc['fit']['ridge']}; wrote {args.out}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
