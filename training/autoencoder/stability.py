"""Stability of the decoder outside the training hull.

Two probes on a ``training.bundle.Bundle``:

* extrapolation: z(t) = (1 - t) z_a + t z_b for t in [-0.5, 1.5] between pairs of materials;
* Gaussian latents: z = mean + s * L e, e ~ N(0, I), L L^T = training covariance, s = 1, 2, 3.

Each decoded material is checked by ``training.energy.physical_check``, the same check as
``Bundle.flags`` (NaN/Inf, negative, directional albedo > 1 at theta_i in {0, 30, 60, 80} deg by a
fixed quadrature) and by ``Bundle.flags``' Mahalanobis test; then
``training.bundle.clamp_latents`` is applied and the check repeated.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from training.energy import physical_check


def _summary(checks: list[dict], maha: np.ndarray, ood_threshold: float) -> dict:
    n = len(checks)
    return {
        "n": n,
        "nan": sum(c["nan"] for c in checks) / n,
        "negative": sum(c["negative"] for c in checks) / n,
        "albedo_over_1": sum(c["albedo_over_1"] for c in checks) / n,
        "non_physical": sum(c["non_physical"] for c in checks) / n,
        "max_albedo_median": float(np.nanmedian([c["max_albedo"] for c in checks])),
        "max_albedo_max": float(np.nanmax([c["max_albedo"] for c in checks])),
        "out_of_distribution": float(np.mean(maha > ood_threshold)),
        "mahalanobis_median": float(np.median(maha)),
    }


def extrapolation_probe(bundle, pairs: list[tuple[str, str]], ts: np.ndarray) -> dict:
    """Per t: fractions over the pairs, plus per-pair max albedo along t."""
    per_t = []
    per_pair = {}
    lat = {m.name: m.latent for m in bundle.materials}
    zs = np.stack([[(1 - t) * lat[a] + t * lat[b] for t in ts] for a, b in pairs])  # (pairs, T, 32)
    checks = physical_check(bundle.decode(zs.reshape(-1, zs.shape[-1])))
    maha = bundle.mahalanobis(zs.reshape(-1, zs.shape[-1])).reshape(len(pairs), len(ts))
    checks = [checks[i * len(ts) : (i + 1) * len(ts)] for i in range(len(pairs))]
    for j, t in enumerate(ts):
        col = [checks[i][j] for i in range(len(pairs))]
        per_t.append({"t": float(t), **_summary(col, maha[:, j], bundle.ood_threshold)})
    for i, (a, b) in enumerate(pairs):
        per_pair[f"{a}->{b}"] = {
            "max_albedo": [c["max_albedo"] for c in checks[i]],
            "non_physical": [c["non_physical"] for c in checks[i]],
            "mahalanobis": maha[i].tolist(),
        }
    return {"t": ts.tolist(), "per_t": per_t, "per_pair": per_pair}


def gaussian_probe(bundle, sigmas=(1.0, 2.0, 3.0), n: int = 200, seed: int = 0) -> dict:
    """Per sigma: fractions before and after ``clamp_latents``."""
    from training.bundle import clamp_latents

    mean, cov = bundle.latent_distribution()
    chol = np.linalg.cholesky(cov + 1e-8 * np.eye(len(cov)))
    rng = np.random.default_rng(seed)
    out = {}
    for s in sigmas:
        z = (mean + s * rng.standard_normal((n, len(mean))) @ chol.T).astype(np.float32)
        before = _summary(
            physical_check(bundle.decode(z)), bundle.mahalanobis(z), bundle.ood_threshold
        )
        zc, changed = clamp_latents(bundle, z)
        after = _summary(
            physical_check(bundle.decode(zc)), bundle.mahalanobis(zc), bundle.ood_threshold
        )
        after["changed_by_clamp"] = float(np.mean(changed))
        out[f"{s:g}"] = {"before_clamp": before, "after_clamp": after}
    return out


def plot_stability(report: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, axes = plt.subplots(1, 2, figsize=(12, 4.5))
    ex = report["extrapolation"]
    for name, rec in ex["per_pair"].items():
        axes[0].plot(ex["t"], rec["max_albedo"], label=name, lw=1)
    axes[0].axhline(1.0, color="k", ls="--", lw=1)
    axes[0].axvspan(0, 1, color="0.9", zorder=-1)
    axes[0].set_xlabel("t (0, 1 = the two materials; shaded = interpolation)")
    axes[0].set_ylabel("max directional albedo of the decoded material")
    axes[0].legend(fontsize=6)
    g = report["gaussian"]
    sig = list(g)
    x = np.arange(len(sig))
    for off, key, lab in ((-0.2, "before_clamp", "decoded"), (0.2, "after_clamp", "clamped")):
        axes[1].bar(x + off, [g[s][key]["non_physical"] for s in sig], 0.35, label=lab)
    axes[1].set_xticks(x, [f"{s} sigma" for s in sig])
    axes[1].set_ylabel("fraction non-physical (NaN / negative / albedo > 1)")
    axes[1].legend()
    fig.tight_layout()
    path.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(path, dpi=110)
    plt.close(fig)
