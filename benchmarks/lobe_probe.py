"""Where a fit's specular lobe goes wrong, seen from the normal (docs/evaluation.md, "haze term").

For one RGL measurement: fits of the default recipe at several haze weights (``--set
haze_weight=W``, seed 0) and the released fit, against the measurement:

- the lobe slice seen from the normal: wo = +z, wi in the x-z plane at 2 theta_h (so h is at
  theta_h, theta_d = theta_h), f_r per RGB channel, and its ratio to the measurement;
- the light gathered from near the normal: at wo = +z, pi * sum(f_r) / N over N
  cosine-distributed wi (so the sum is the cosine-weighted integral of f_r over those
  directions), split into theta_i bins of 10 degrees;
- the environment-lit sphere's SSIM (the accuracy protocol's ``env`` view).

Frames and units are those of ``training.conventions``: local shading frame, +z the normal,
both vectors pointing away from the surface, f_r in 1/sr without the cosine. Writes
``benchmarks/results/lobe_probe.json`` and ``.png``. Under the heavy-job lock, about 1 minute:

    flock /tmp/nbrdf-heavy.lock .venv/bin/python benchmarks/lobe_probe.py
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

THETA_H_DEG = (0.5, 1.0, 1.5, 2.0, 3.0, 4.0, 5.0, 6.0, 8.0, 10.0)
GATHER_BINS_DEG = (0, 10, 20, 30, 40, 50, 60, 70, 80, 90)


def lobe_slice(fr, theta_h_deg=THETA_H_DEG) -> np.ndarray:
    """(len(theta_h), 3) f_r at wo = +z, wi = (sin 2theta_h, 0, cos 2theta_h)."""
    t = np.radians(np.asarray(theta_h_deg, dtype=np.float64))
    wo = np.tile([0.0, 0.0, 1.0], (len(t), 1))
    wi = np.stack([np.sin(2 * t), 0 * t, np.cos(2 * t)], -1)
    return np.asarray(fr(wi, wo), dtype=np.float64)


def gathered(fr, n: int = 400_000, seed: int = 5) -> np.ndarray:
    """(len(GATHER_BINS_DEG) - 1, 3) pi * sum over cosine-distributed wi of f_r / n, per theta_i
    bin, at wo = +z (the bins sum to the directional albedo)."""
    rng = np.random.default_rng(seed)
    u1, u2 = rng.random(n), rng.random(n)
    r, phi = np.sqrt(u1), 2 * np.pi * u2
    wi = np.stack([r * np.cos(phi), r * np.sin(phi), np.sqrt(1 - u1)], -1)
    wo = np.tile([0.0, 0.0, 1.0], (n, 1))
    f = np.asarray(fr(wi, wo), dtype=np.float64)
    theta_i = np.degrees(np.arccos(np.clip(wi[:, 2], -1, 1)))
    lo, hi = np.asarray(GATHER_BINS_DEG[:-1]), np.asarray(GATHER_BINS_DEG[1:])
    return np.stack([np.pi * f[(theta_i >= a) & (theta_i < b)].sum(0) / n for a, b in zip(lo, hi)])


def _ratio(a: np.ndarray, b: np.ndarray) -> list:
    """a / b as nested lists, None where b is 0 (JSON has no inf or NaN)."""
    r = np.divide(a, b, out=np.full_like(a, np.nan), where=b > 0)
    return [[None if np.isnan(v) else float(v) for v in row] for row in r]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--material", default="cc_iris_purple_gem_rgb")
    ap.add_argument("--weights", type=float, nargs="+", default=[2.0, 0.5], help="haze weights")
    ap.add_argument("--seed", type=int, default=0)
    ap.add_argument("--out", type=Path, default=Path("benchmarks/results/lobe_probe.json"))
    args = ap.parse_args()

    import torch

    from training.evaluate import ProtocolConfig, evaluate, render_views
    from training.fit.config import FitConfig
    from training.fit.run import dim_rule, machine, sets_for
    from training.fit.sources import open_source
    from training.fit.train import fit_sets
    from training.formats import load_weights

    torch.set_num_threads(2)
    ref = open_source(f"data/rgl-measured/{args.material}.bsdf")
    proto = ProtocolConfig(light_thetas_deg=())
    ref_env = render_views(ref.brdf, proto)
    models = {"released": load_weights(f"data/nbrdf/rgl/{args.material}.h5")}
    recipes = {}
    for w in args.weights:
        cfg = FitConfig(progress=False, threads=2, seed=args.seed, haze_weight=w).validate()
        train, held = sets_for(ref.brdf, cfg, ref.spec)
        cfg, rule = dim_rule(cfg, train)
        res = fit_sets([train], [held], cfg, desc=f"haze weight {w:g}")
        models[f"haze_weight_{w:g}"] = res.model().to_weights()
        recipes[f"haze_weight_{w:g}"] = {**cfg.to_dict(), "dim_rule": rule}

    ref_slice, ref_gather = lobe_slice(ref.brdf.fr), gathered(ref.brdf.fr)
    doc = {
        "material": args.material,
        "sha256": ref.sha256,
        "command": "flock /tmp/nbrdf-heavy.lock .venv/bin/python benchmarks/lobe_probe.py "
        f"--material {args.material} --weights {' '.join(f'{w:g}' for w in args.weights)} "
        f"--seed {args.seed}",
        "machine": machine(),
        "theta_h_deg": list(THETA_H_DEG),
        "gather_bins_deg": list(GATHER_BINS_DEG),
        "reference": {"slice": ref_slice.tolist(), "gathered": ref_gather.tolist()},
        "models": {},
        "recipes": recipes,
    }
    for name, m in models.items():
        s, g = lobe_slice(m.fr), gathered(m.fr)
        env = evaluate(m, ref.brdf, proto, ref_env)["images"]["env"]
        doc["models"][name] = {
            "slice": s.tolist(),
            "slice_ratio": _ratio(s, ref_slice),
            "gathered": g.tolist(),
            "gathered_ratio": _ratio(g, ref_gather),
            "env_ssim": env["ssim"],
        }
        print(
            f"{name:18s} env SSIM {env['ssim']:.4f}  green within 10 deg {g[0, 1]:.4f} "
            f"(measured {ref_gather[0, 1]:.4f}, {g[0, 1] / ref_gather[0, 1] - 1:+.1%})  "
            "green lobe / measured at theta_h "
            + " ".join(f"{t:g}:{r:.2f}" for t, r in zip(THETA_H_DEG, s[:, 1] / ref_slice[:, 1]))
        )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    args.out.write_text(json.dumps(doc, indent=1))
    chart(doc, args.out.with_suffix(".png"))
    print(f"wrote {args.out}")


def chart(doc: dict, path: Path) -> None:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, (a, b) = plt.subplots(1, 2, figsize=(11, 4))
    th = doc["theta_h_deg"]
    a.semilogy(th, np.asarray(doc["reference"]["slice"])[:, 1], "k-o", label="measured")
    mid = [(lo + hi) / 2 for lo, hi in zip(doc["gather_bins_deg"][:-1], doc["gather_bins_deg"][1:])]
    b.plot(mid, np.asarray(doc["reference"]["gathered"])[:, 1], "k-o", label="measured")
    for name, m in doc["models"].items():
        label = f"{name} (env SSIM {m['env_ssim']:.4f})"
        a.semilogy(th, np.asarray(m["slice"])[:, 1], "-s", label=label)
        b.plot(mid, np.asarray(m["gathered"])[:, 1], "-s", label=label)
    a.set(xlabel="theta_h (deg), wo = normal", ylabel="green f_r (1/sr)", title="lobe slice")
    b.set(
        xlabel="theta_i bin centre (deg)",
        ylabel="pi * sum f_r / N (green)",
        title="light gathered at wo = normal",
    )
    for ax in (a, b):
        ax.grid(alpha=0.3)
        ax.legend(fontsize=7)
    fig.suptitle(doc["material"])
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


if __name__ == "__main__":
    main()
