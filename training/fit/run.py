"""From a SOURCE to a fitted weights file and its JSON report."""

from __future__ import annotations

import json
import os
import platform
import time

from training.brdf import BRDF
from training.fit.config import FitConfig
from training.fit.dataset import build_training_set
from training.fit.outputs import check_output, report_path
from training.fit.sources import Source
from training.fit.train import FitResult, fit_sets


def sets_for(brdf: BRDF, cfg: FitConfig, what: str = "source"):
    """(training set, held-out set) for one BRDF; seeds ``cfg.seed`` and ``cfg.seed + 1``."""
    train = build_training_set(
        brdf, cfg.samples, cfg.sampling, cfg.seed, cfg.anisotropic, what=what
    )
    # the held-out set always uses Rusinkiewicz sampling so recipes compare on one yardstick
    held = build_training_set(
        brdf, cfg.holdout, "rusinkiewicz", cfg.seed + 1_000_003, cfg.anisotropic, what=what
    )
    return train, held


def dim_rule(cfg: FitConfig, train) -> tuple[FitConfig, dict]:
    """The recipe for one material's training set: ``cfg``, or with ``lr = cfg.dim_lr``,
    dead-unit revival through ``cfg.dim_revive_until``, ``haze_eps = cfg.dim_haze_eps`` (when
    the haze term is on) and ``haze_weight = cfg.dim_haze_weight`` (each unless None) when the
    median of f_true cos theta_i (mean of RGB, from the stored log(1 + f cos)) is below
    ``cfg.dim_threshold``; plus the facts for the report."""
    import dataclasses

    import torch

    median = float(torch.expm1(train.target.double()).mean(1).median())
    dim = cfg.dim_threshold is not None and median < cfg.dim_threshold
    used = cfg
    if dim:
        revive = cfg.revive_until if cfg.dim_revive_until is None else cfg.dim_revive_until
        haze = cfg.haze_eps
        if haze is not None and cfg.dim_haze_eps is not None:
            haze = cfg.dim_haze_eps
        weight = cfg.haze_weight if cfg.dim_haze_weight is None else cfg.dim_haze_weight
        used = dataclasses.replace(
            cfg, lr=cfg.dim_lr, revive_until=revive, haze_eps=haze, haze_weight=weight
        )
    info = {
        "median_f_cos": median,
        "threshold": cfg.dim_threshold,
        "dim": dim,
        "lr": used.lr,
        "revive_until": used.revive_until,
        "haze_eps": used.haze_eps,
        "haze_weight": used.haze_weight,
    }
    return used, info


def fit_brdf(brdf: BRDF, cfg: FitConfig | None = None, desc: str = "fit") -> FitResult:
    """Fit one NBRDF to ``brdf`` (anything with ``fr(wi, wo) -> (N, 3)``), with the
    dim-material rule (``dim_rule``)."""
    cfg = (cfg or FitConfig()).validate()
    if getattr(brdf, "anisotropic", False) and not cfg.anisotropic:
        import warnings

        warnings.warn("anisotropic source fitted with an isotropic network", stacklevel=2)
    train, held = sets_for(brdf, cfg, getattr(brdf, "name", "source"))
    cfg, _ = dim_rule(cfg, train)
    return fit_sets([train], [held], cfg, desc=desc)


def cpu_model() -> str:
    """The CPU's model name (``platform.processor()`` is empty on Linux: /proc/cpuinfo)."""
    try:
        with open("/proc/cpuinfo", encoding="utf-8", errors="replace") as f:
            for line in f:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor() or ""


def machine() -> dict:
    """What a fit ran on: fits are deterministic for a seed within one environment, but another
    torch or numpy release, or another CPU (other vector kernels), can change float summation
    order, and with it the fit (by about the spread between seeds on the dim materials)."""
    import os

    import numpy
    import torch

    return {
        "python": platform.python_version(),
        "cpu": cpu_model(),
        "cores": os.cpu_count(),
        "torch": torch.__version__,
        "torch_threads": torch.get_num_threads(),
        "numpy": numpy.__version__,
    }


def make_report(result: FitResult, cfg: FitConfig, source, index: int = 0, **more) -> dict:
    return {
        "source": source.spec,
        "source_kind": source.kind,
        "source_sha256": source.sha256,
        "name": source.name,
        "epochs": result.epochs,
        "best_epoch": result.best_epoch[index],
        "stopped": result.stopped,
        "seconds": round(result.seconds, 3),
        "train_loss": result.train_loss[index],
        "heldout_loss": result.heldout_loss[index],
        "heldout_eq1": result.heldout_eq1[index],
        "loss": "Eq. 1: mean |log(1 + f_true cos_i) - log(1 + f_pred cos_i)|"
        + (
            ""
            if cfg.haze_eps is None
            else f" + {cfg.haze_weight:g} * mean |log({cfg.haze_eps:g} + f_true cos_i) - "
            f"log({cfg.haze_eps:g} + f_pred cos_i)|"
        ),
        "options": cfg.to_dict(),
        "hidden": list(result.hidden),
        "n_weights": int(result.flat.shape[1]),
        "revived_units": result.revived[index] if result.revived else 0,
        "history": [
            {
                **h,
                "train": h["train"][index],
                "heldout": h["heldout"][index],
                "heldout_eq1": h["heldout_eq1"][index],
            }
            for h in result.history
        ],
        "machine": machine(),
        **more,
    }


def save_fit(
    result: FitResult, cfg: FitConfig, source, out: str | os.PathLike, index: int = 0, **more
) -> dict:
    """Write weights ``out`` (format by suffix) and the report beside it; returns the report."""
    from training.formats import save_weights
    from training.formats.errors import atomic_write_text
    from training.weights import NetworkWeights

    model = result.model(index)
    weights: NetworkWeights = model.to_weights(name=source.name, source=f"nbrdf fit {source.spec}")
    report = make_report(result, cfg, source, index, **more)
    save_weights(weights, out)
    atomic_write_text(report_path(out), json.dumps(report, indent=1) + "\n")
    return report


def fit_to_file(
    source: str | Source,
    out: str | os.PathLike,
    cfg: FitConfig | None = None,
    data_dir=None,
) -> dict:
    """Open SOURCE (or take an opened ``Source``), fit, write ``out`` and its report; nothing
    is written if anything fails, and a bad output fails before the source is read."""
    from training.fit.sources import open_source

    cfg = (cfg or FitConfig()).validate()
    check_output(out, cfg)
    t0 = time.perf_counter()
    if not isinstance(source, Source):
        source = open_source(source, data_dir)
    train, held = sets_for(source.brdf, cfg, source.spec)
    t_data = time.perf_counter() - t0
    used, rule = dim_rule(cfg, train)
    result = fit_sets([train], [held], used, desc=source.name)
    return save_fit(result, used, source, out, data_seconds=round(t_data, 3), dim_rule=rule)
