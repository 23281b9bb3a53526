"""Stability report sections (a) and (b) (``nbrdf bench --stability``).

(a) ``stability_grazing``: the released 675-weight NBRDFs against the measured RGL ground truth,
    paper Eq. 1 error per direction pair (uniform hemisphere pairs, fresh seed) binned by
    theta_i and theta_o; and mirror-like materials: analytic GGX at shrinking roughness fitted
    by a 675-weight NBRDF (the LOD table's reduced recipe), error and the peak value at the
    mirror direction against the truth.
(b) ``stability_analytic``: the analytic fits (GGX, Blinn-Phong, Cook-Torrance) to the RGL data
    from random starts (roughness log-uniform over its whole range), same loss and Adam recipe
    as ``training.baselines.fit``: spread of the final losses and failures (non-finite, or a
    final loss more than 25 % above the best start: a local minimum).
"""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np

from training.loss import eq1_error

BIN_DEG = 10
RANDOM_STARTS = 5
START_STEPS = 100
START_PAIRS = 8_000
START_RANGES = {
    "ggx": ("alpha", 0.003, 1.0),
    "blinn-phong": ("n", 1.0, 2e4),
    "cook-torrance": ("m", 0.003, 1.0),
}
MIRROR_ALPHAS = (0.01, 0.03, 0.1, 0.3)


def _rgl(data_dir) -> list[tuple[str, object, object]]:
    from training.data import default_data_dir
    from training.formats.rgl import RGLMeasured
    from training.library import Library

    d = Path(data_dir or default_data_dir())
    lib = Library(d)
    out = []
    for p in sorted((d / "rgl-measured").glob("*.bsdf")):
        name = p.name[: -len(".bsdf")]
        if name in lib.names():
            out.append((name, RGLMeasured(p), lib.load(name)))
    return out


def binned_errors(model, ref, n: int = 200_000, seed: int = 424242) -> np.ndarray:
    """(9, 9) mean Eq. 1 error per (theta_i, theta_o) 10-degree bin; NaN where empty."""
    from training.fit.dataset import evaluate_source
    from training.fit.sampling import sample_directions

    wi, wo = sample_directions(n, "hemisphere", seed)
    f_ref, ok = evaluate_source(ref, wi, wo)
    wi, wo, f_ref = wi[ok], wo[ok], f_ref[ok]
    f = np.asarray(model.fr(wi, wo), dtype=np.float64)
    c = wi[:, 2:3]
    err = eq1_error(f, f_ref, c).mean(-1)
    ti = np.clip((np.degrees(np.arccos(wi[:, 2])) // BIN_DEG).astype(int), 0, 8)
    to = np.clip((np.degrees(np.arccos(wo[:, 2])) // BIN_DEG).astype(int), 0, 8)
    s, k = np.zeros((9, 9)), np.zeros((9, 9))
    np.add.at(s, (ti, to), err)
    np.add.at(k, (ti, to), 1)
    with np.errstate(invalid="ignore"):
        return s / k


def mirror_like(table_cfg=None) -> list[dict]:
    """GGX at each alpha of ``MIRROR_ALPHAS`` fitted by a (21, 21) NBRDF: errors and peaks."""
    from training.analytic import GGX
    from training.fit.run import sets_for
    from training.fit.train import fit_sets
    from training.lod.table import TableConfig

    cfg = (table_cfg or TableConfig()).fit_config((21, 21))
    srcs = [GGX(alpha=a, kd=(0.02, 0.02, 0.02), ks=(0.9, 0.9, 0.9)) for a in MIRROR_ALPHAS]
    sets = [sets_for(s, cfg, f"ggx alpha={a}") for s, a in zip(srcs, MIRROR_ALPHAS)]
    res = fit_sets([s[0] for s in sets], [s[1] for s in sets], cfg, desc="mirror-like fits")
    out = []
    for j, (src, a) in enumerate(zip(srcs, MIRROR_ALPHAS)):
        w = res.model(j).to_weights()
        th = np.radians([0.0, 30.0, 60.0, 75.0])
        wi = np.stack([np.sin(th), 0 * th, np.cos(th)], -1)
        wo = wi * np.array([-1, -1, 1])
        peak_true = np.asarray(src.fr(wi, wo)).mean(-1)
        peak_fit = np.asarray(w.fr(wi, wo)).mean(-1)
        err = binned_errors(w, src, 100_000)
        out.append(
            {
                "alpha": a,
                "heldout_loss": getattr(res, "heldout_eq1", res.heldout_loss)[j],
                "grazing_error": float(np.nanmean(err[8:, :])),
                "overall_error": float(np.nanmean(err)),
                "mirror_thetas_deg": [0, 30, 60, 75],
                "peak_ratio": (peak_fit / peak_true).tolist(),
            }
        )
    return out


def grazing(res: Path, data_dir, table_cfg=None) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from training.lod.stability_report import grazing_summary
    from training.stability.report import write_section

    mats = _rgl(data_dir)
    maps = {name: binned_errors(w, ref) for name, ref, w in mats}
    from training.lod.table import TableConfig

    tc = table_cfg or TableConfig()
    mirror = mirror_like(tc)
    recipe = f"{tc.samples} pairs, {tc.max_epochs} epochs, lr {tc.lr:g} one-cycle"
    fig, axes = plt.subplots(1, len(maps) + 1, figsize=(3.3 * (len(maps) + 1), 3.3))
    vmax = max(float(np.nanmax(m)) for m in maps.values())
    for ax, (name, m) in zip(axes, maps.items()):
        im = ax.imshow(m, origin="lower", extent=(0, 90, 0, 90), vmin=0, vmax=vmax, cmap="magma")
        ax.set_title(name, fontsize=7)
        ax.set_xlabel("theta_o (deg)", fontsize=7)
        ax.set_ylabel("theta_i (deg)", fontsize=7)
        ax.tick_params(labelsize=6)
    fig.colorbar(im, ax=axes[len(maps) - 1], fraction=0.046)
    ax = axes[-1]
    for k, lab in (("grazing_error", "theta_i >= 80 deg"), ("overall_error", "all pairs")):
        ax.plot([r["alpha"] for r in mirror], [r[k] for r in mirror], "o-", label=lab)
    ax.plot(
        [r["alpha"] for r in mirror],
        [r["peak_ratio"][0] for r in mirror],
        "s--",
        label="peak fit/true (normal)",
    )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("GGX alpha (mirror-like -> rough)", fontsize=7)
    ax.legend(fontsize=6)
    ax.set_title("NBRDF fit of GGX", fontsize=7)
    fig.suptitle(
        "(a) Eq. 1 error of released NBRDFs vs RGL data by theta_i, theta_o; mirror-like GGX fits",
        fontsize=8,
    )
    fig.tight_layout()
    fig_path = res / "stability_grazing.png"
    fig.savefig(fig_path, dpi=100)
    plt.close(fig)
    data = {n: np.where(np.isnan(m), None, m).tolist() for n, m in maps.items()}
    (res / "stability_grazing_data.json").write_text(
        json.dumps({"bins_deg": BIN_DEG, "maps": data, "mirror_like": mirror}, indent=1)
    )
    return write_section(
        res,
        "grazing",
        "a",
        f"nbrdf bench --stability {res}",
        grazing_summary(maps, mirror, recipe),
        str(res / "stability_grazing.png"),
    )


def _random_start_fits(model_name: str, train, n_starts: int, seed: int) -> list[float | None]:
    """Final Eq. 1 loss of Adam from ``n_starts`` random starts (training.baselines.fit recipe)."""
    import torch

    from training.baselines import BASELINES
    from training.baselines.fit import adam_from_start

    model = BASELINES[model_name]
    key, lo, hi = START_RANGES[model_name]
    g = np.random.default_rng(seed)
    idx = g.choice(len(train), size=min(START_PAIRS, len(train)), replace=False)
    wi = torch.from_numpy(train.wi[idx]).float()
    wo = torch.from_numpy(train.wo[idx]).float()
    cos, target = train.cos_i[idx], train.target[idx]
    out = []
    for _ in range(n_starts):
        start = {**model.starts()[0], key: float(math.exp(g.uniform(math.log(lo), math.log(hi))))}
        out.append(adam_from_start(model, start, wi, wo, cos, target, START_STEPS)[1])
    return out


def analytic(res: Path, data_dir, n_starts: int = RANDOM_STARTS) -> Path:
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    import torch

    from training.fit.dataset import build_training_set
    from training.lod.stability_report import analytic_summary
    from training.stability.report import write_section

    torch.set_num_threads(1)
    rows = {}
    for name, ref, _ in _rgl(data_dir):
        train = build_training_set(ref, 60_000, "rusinkiewicz", 0, what=name)
        rows[name] = {m: _random_start_fits(m, train, n_starts, 7) for m in START_RANGES}
    fig, axes = plt.subplots(1, len(START_RANGES), figsize=(13, 3.6), sharey=True)
    for ax, m in zip(axes, START_RANGES):
        for i, r in enumerate(rows.values()):
            v = [x for x in r[m] if x is not None]
            ax.plot([i] * len(v), v, "o", alpha=0.6)
            bad = sum(x is None for x in r[m])
            if bad:
                ax.annotate(f"{bad} NaN", (i, max(v) if v else 0), fontsize=6)
        ax.set_xticks(range(len(rows)), [n[:14] for n in rows], rotation=40, fontsize=6)
        ax.set_yscale("log")
        ax.set_title(f"{m}: {n_starts} random starts", fontsize=8)
    axes[0].set_ylabel("final Eq. 1 loss")
    fig.tight_layout()
    fig_path = res / "stability_analytic.png"
    fig.savefig(fig_path, dpi=100)
    plt.close(fig)
    (res / "stability_analytic_data.json").write_text(
        json.dumps({"ranges": START_RANGES, "final_losses": rows}, indent=1)
    )
    return write_section(
        res,
        "analytic",
        "b",
        f"nbrdf bench --stability {res}",
        analytic_summary(rows),
        str(res / "stability_analytic.png"),
    )


def write_sections(res: Path, data_dir, table: dict | None = None) -> list[Path]:
    from training.lod.table import TableConfig

    cfg = None
    if table and table.get("config"):
        c = dict(table["config"])
        c = {k: tuple(v) if isinstance(v, list) else v for k, v in c.items()}
        cfg = TableConfig(**c)
    return [grazing(res, data_dir, cfg), analytic(res, data_dir)]
