"""Fitting the parametric baselines on the same samples and loss (paper Eq. 1) as the NBRDFs:
Adam on unconstrained parameters from every start of the model's grid, then the best start
refined by L-BFGS. Every start's final loss is recorded, so start-dependent fits show up."""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import torch

from training.baselines.models import BASELINES, Baseline
from training.fit.dataset import TrainingSet
from training.loss import eq1_residual


@dataclass
class FittedBaseline:
    """A fitted parametric BRDF with the numpy ``fr`` of the BRDF protocol."""

    model: Baseline
    raw: dict
    name: str
    anisotropic: bool = False

    def params(self) -> dict[str, list[float]]:
        return {k: v.detach().double().tolist() for k, v in self.model.physical(self.raw).items()}

    def fr(self, wi: np.ndarray, wo: np.ndarray) -> np.ndarray:
        with torch.no_grad():
            a = torch.as_tensor(np.asarray(wi), dtype=torch.float64)
            b = torch.as_tensor(np.asarray(wo), dtype=torch.float64)
            raw = {k: v.double() for k, v in self.raw.items()}
            return self.model.fr(a, b, raw).numpy()


def _loss(model: Baseline, raw: dict, wi, wo, cos, target) -> torch.Tensor:
    f = model.fr(wi, wo, raw)
    return eq1_residual(f, cos, target).mean()


def adam_from_start(
    model: Baseline, start: dict, wi, wo, cos, target, steps: int
) -> tuple[dict, float | None]:
    """Adam (lr 0.05, cosine-decayed to 1e-3) on the Eq. 1 loss from one start; returns the
    raw parameters and the final loss (None when it is not finite)."""
    raw = {k: v.float().clone().requires_grad_(True) for k, v in model.raw_init(start).items()}
    opt = torch.optim.Adam(list(raw.values()), lr=0.05)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, steps, eta_min=1e-3)
    for _ in range(steps):
        opt.zero_grad()
        loss = _loss(model, raw, wi, wo, cos, target)
        if not torch.isfinite(loss):
            break
        loss.backward()
        opt.step()
        sched.step()
    with torch.no_grad():
        final = float(_loss(model, raw, wi, wo, cos, target))
    return raw, final if np.isfinite(final) else None


def fit_baseline(
    name: str,
    train: TrainingSet,
    n: int = 30_000,
    steps: int = 200,
    lbfgs_steps: int = 30,
    seed: int = 0,
) -> tuple[FittedBaseline, dict]:
    """Fit baseline ``name`` on (a seeded subset of) ``train``; returns it and a report."""
    if name not in BASELINES:
        raise ValueError(f"unknown baseline {name!r}; known: {', '.join(BASELINES)}")
    model = BASELINES[name]
    sub = train.subset(n, seed)
    wi = torch.from_numpy(sub.wi).float()
    wo = torch.from_numpy(sub.wo).float()
    cos, target = sub.cos_i, sub.target
    t0 = time.perf_counter()
    runs = []
    for start in model.starts():
        raw, final = adam_from_start(model, start, wi, wo, cos, target, steps)
        runs.append({"start": start, "loss": final, "raw": raw})
    ok = [r for r in runs if r["loss"] is not None]
    if not ok:
        raise RuntimeError(f"{name}: every start diverged")
    best = min(ok, key=lambda r: r["loss"])
    raw = {k: v.detach().clone().requires_grad_(True) for k, v in best["raw"].items()}
    opt = torch.optim.LBFGS(
        list(raw.values()), lr=0.5, max_iter=lbfgs_steps, line_search_fn="strong_wolfe"
    )

    def closure():
        opt.zero_grad()
        loss = _loss(model, raw, wi, wo, cos, target)
        loss.backward()
        return loss

    try:
        opt.step(closure)
    except RuntimeError:
        pass
    with torch.no_grad():
        refined = float(_loss(model, raw, wi, wo, cos, target))
    if not np.isfinite(refined) or refined > best["loss"]:
        raw, refined = best["raw"], best["loss"]
    fitted = FittedBaseline(model, {k: v.detach() for k, v in raw.items()}, name)
    losses = [r["loss"] for r in runs]
    finite = [v for v in losses if v is not None]
    report = {
        "model": name,
        "cite": model.cite,
        "n_params": model.n_params,
        "memory_bytes": 4 * model.n_params,
        "loss": refined,
        "start_losses": losses,
        "start_spread": (max(finite) - min(finite)) / max(min(finite), 1e-12),
        "failed_starts": sum(v is None for v in losses),
        "params": fitted.params(),
        "seconds": round(time.perf_counter() - t0, 2),
    }
    return fitted, report
