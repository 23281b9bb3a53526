"""The fitting loop: K NBRDFs (K = 1 for ``nbrdf fit``) trained at once with Adam on the
paper's Eq. 1, mean over pairs and channels of

    | log(1 + f_true cos theta_i) - log(1 + f_pred cos theta_i) |,

(plus the optional haze term), keeping the weights with the lowest held-out objective and, with
``patience``, stopping early. The K networks are one stacked (K, P) parameter
(``training.model``); the loss is the sum of the K per-material means, and Adam is
element-wise, so each material trains as it would alone (up to float summation order, and on
the first N pairs of its set, N the shortest set's length).
"""

from __future__ import annotations

import math
import time
from collections.abc import Sequence
from dataclasses import dataclass, field

import numpy as np
import torch
from torch import Tensor

from training.fit.config import FitConfig, Init
from training.fit.dataset import TrainingSet
from training.fit.revive import revive_dead_units
from training.fit.step import loss_and_grad
from training.loss import eq1_residual
from training.model import NBRDF, batched_raw, expm1_relu, flatten, n_weights, unflatten


def objective(
    pred_fr: Tensor,
    cos_i: Tensor,
    target: Tensor,
    haze: Tensor | None,
    cfg: FitConfig,
    ramp: float = 1.0,
) -> tuple[Tensor, Tensor]:
    """(training objective (K,), Eq. 1 (K,)) for (K, N, 3) predictions; ``haze`` (K, N, 3) =
    log(haze_eps + f_true cos) or None (then the objective is Eq. 1)."""
    eq1 = eq1_residual(pred_fr, cos_i, target).mean((1, 2))
    if haze is None:
        return eq1, eq1
    term = (torch.log(cfg.haze_eps + pred_fr * cos_i) - haze).abs().mean((1, 2))
    return eq1 + ramp * cfg.haze_weight * term, eq1


def train_activation(raw: Tensor, straight_through: bool) -> Tensor:
    """The training output activation as an autograd expression (the reference that
    ``training.fit.step`` is tested against): ``expm1_relu``, or with ``straight_through`` the
    same values with the gradient of expm1 (the clamp passes gradients)."""
    if not straight_through:
        return expm1_relu(raw)
    e = torch.expm1(raw)
    return e + (torch.relu(e) - e).detach()


def init_flat(k: int, hidden: Sequence[int], init: Init, seed: int) -> Tensor:
    """(K, P) initial weights, deterministic for ``seed``: the same row for every material, so
    a material fitted in a batch starts (and ends) exactly as it would fitted alone."""
    gen = torch.Generator().manual_seed(int(seed))
    rows = []
    for _ in range(1):
        net = NBRDF(hidden)
        layers = []
        for layer in net.layers:
            fan_out, fan_in = layer.weight.shape
            if init == "glorot":
                a = math.sqrt(6.0 / (fan_in + fan_out))
                w = (torch.rand(fan_out, fan_in, generator=gen) * 2 - 1) * a
                b = torch.zeros(fan_out)
            else:  # nn.Linear default: U(-1/sqrt(fan_in), 1/sqrt(fan_in)) for W and b
                a = 1.0 / math.sqrt(fan_in)
                w = (torch.rand(fan_out, fan_in, generator=gen) * 2 - 1) * a
                b = (torch.rand(fan_out, generator=gen) * 2 - 1) * a
            layers.append((w[None], b[None]))
        rows.append(flatten(layers))
    return torch.cat(rows, 0).expand(k, -1).clone()


@dataclass
class FitResult:
    flat: Tensor
    """(K, P) best weights (lowest held-out loss), float32 on the CPU"""
    hidden: tuple[int, ...]
    anisotropic: bool
    epochs: int
    """epochs run"""
    best_epoch: list[int]
    """per material, the epoch (1-based) whose weights were kept"""
    train_loss: list[float]
    """per material, the training loss of the kept epoch (running mean over its batches)"""
    heldout_loss: list[float]
    """per material, the held-out training objective of the kept weights (= Eq. 1 without a
    haze term); the kept weights are those with the lowest value"""
    heldout_eq1: list[float]
    """per material, the held-out Eq. 1 loss of the kept weights"""
    seconds: float
    """wall time of the loop (excludes building the training sets)"""
    stopped: str
    """'max_epochs' | 'early_stopping' | 'target_loss' | 'time_limit'"""
    history: list[dict] = field(default_factory=list)
    """per epoch: epoch, seconds, train (K), heldout (K), lr, revived (K)"""
    revived: list[int] = field(default_factory=list)
    """per material, dead hidden units revived during the fit (``FitConfig.revive_until``)"""

    def model(self, index: int = 0) -> NBRDF:
        net = NBRDF(self.hidden, self.anisotropic)
        with torch.no_grad():
            for layer, (w, b) in zip(net.layers, unflatten(self.flat[index], self.hidden)):
                layer.weight.copy_(w)
                layer.bias.copy_(b)
        return net


def _stack(sets: Sequence[TrainingSet], device: str) -> tuple[Tensor, Tensor, Tensor]:
    n = min(len(s) for s in sets)
    x = torch.stack([s.x[:n] for s in sets]).to(device)
    c = torch.stack([s.cos_i[:n] for s in sets]).to(device)
    t = torch.stack([s.target[:n] for s in sets]).to(device)
    return x, c, t


def _haze_target(t: Tensor, cfg: FitConfig) -> Tensor | None:
    """log(eps + f cos) from the stored log(1 + f cos), or None without a haze term."""
    return None if cfg.haze_eps is None else torch.log(cfg.haze_eps + torch.expm1(t))


def _heldout(flat: Tensor, hidden, hx, hc, ht, hh, cfg: FitConfig) -> tuple[Tensor, Tensor]:
    """(objective (K,), Eq. 1 (K,)) on the held-out set, in chunks."""
    with torch.no_grad():
        obj, eq1, n = 0.0, 0.0, hx.shape[1]
        for s in range(0, n, 65536):
            sl = slice(s, s + 65536)
            pred = expm1_relu(batched_raw(unflatten(flat, hidden), hx[:, sl]))
            a, b = objective(pred, hc[:, sl], ht[:, sl], None if hh is None else hh[:, sl], cfg)
            w = hx[:, sl].shape[1] / n
            obj, eq1 = obj + a * w, eq1 + b * w
        return obj, eq1


def _scheduler(opt, cfg: FitConfig, steps_per_epoch: int):
    total = cfg.max_epochs * steps_per_epoch
    if cfg.schedule == "onecycle":
        return torch.optim.lr_scheduler.OneCycleLR(
            opt, max_lr=cfg.lr, total_steps=total, pct_start=0.15, div_factor=10.0
        )
    if cfg.schedule == "cosine":
        return torch.optim.lr_scheduler.CosineAnnealingLR(opt, T_max=total, eta_min=cfg.lr / 100)
    return None


def fit_sets(
    train: Sequence[TrainingSet],
    heldout: Sequence[TrainingSet],
    cfg: FitConfig,
    init: Tensor | None = None,
    desc: str = "fit",
) -> FitResult:
    """Train K = len(train) networks; ``init`` (K, P) overrides the configured init."""
    from tqdm.auto import tqdm

    cfg.validate()
    torch.set_num_threads(cfg.threads)
    torch.manual_seed(cfg.seed)
    k, hidden, dev = len(train), tuple(cfg.hidden), cfg.device
    x, c, t = _stack(train, dev)
    hx, hc, ht = _stack(heldout, dev)
    th, hh = _haze_target(t, cfg), _haze_target(ht, cfg)
    n = x.shape[1]
    p0 = init if init is not None else init_flat(k, hidden, cfg.init, cfg.seed)
    if p0.shape != (k, n_weights(hidden)):
        raise ValueError(
            f"init weights have shape {tuple(p0.shape)}, expected {(k, n_weights(hidden))}"
        )
    flat = torch.nn.Parameter(p0.detach().clone().float().to(dev))
    opt = torch.optim.Adam([flat], lr=cfg.lr, betas=(0.9, cfg.adam_beta2))
    bs = min(cfg.batch_size, n)
    steps = math.ceil(n / bs)
    sched = _scheduler(opt, cfg, steps)
    gen = torch.Generator().manual_seed(cfg.seed + 7)
    # one revival generator per material, so that a stacked fit revives as separate fits do
    revive_gens = [torch.Generator().manual_seed(cfg.seed + 11) for _ in range(k)]
    revived = [0] * k
    best, best_eq1 = _heldout(flat.detach(), hidden, hx, hc, ht, hh, cfg)
    best_flat, best_epoch = flat.detach().clone(), [0] * k
    best_train = [float("nan")] * k
    stall, history, stopped = np.zeros(k, dtype=int), [], "max_epochs"
    t0 = time.perf_counter()
    bar = tqdm(range(1, cfg.max_epochs + 1), desc=desc, disable=not cfg.progress, unit="epoch")
    epoch = 0
    # one (K, N, 10 or 13) array [x | cos_i | target | haze target]; each step gathers its
    # batch (the epoch's permutation, sliced) with one gather and transposes it to the
    # feature-major (K, 10 or 13, batch) layout of ``training.fit.step``, whose hand-written
    # forward and backward pass (checked against autograd in
    # tests/training/fit/test_fit_step.py) take 0.6 to 0.85 times autograd's time per epoch on
    # 2 CPU cores
    packed = torch.cat([x, c, t] + ([] if th is None else [th]), dim=2)
    del x, c, t, th
    for epoch in bar:
        perm = torch.randperm(n, generator=gen).to(dev)
        progress = (epoch - 1) / cfg.max_epochs
        ramp = min(1.0, max(0.0, (progress - cfg.haze_start) / 0.2))
        run = torch.zeros(k, device=dev)
        for s in range(0, n, bs):
            batch = packed[:, perm[s : s + bs]].transpose(1, 2).contiguous()
            per, grad = loss_and_grad(
                flat, hidden, batch, cfg.straight_through, cfg.haze_eps, ramp * cfg.haze_weight
            )  # (K,), (K, P)
            flat.grad = grad
            opt.step()
            if sched is not None:
                sched.step()
            run += per * batch.shape[2]
        train_loss = (run / n).cpu()
        now = [0] * k
        if cfg.revive_until is not None and epoch <= cfg.revive_until * cfg.max_epochs:
            now = revive_dead_units(
                flat, opt, hidden, hx[:, : cfg.revive_probe], revive_gens, cfg.revive_dead_share
            )
            revived = [a + b for a, b in zip(revived, now)]
        held, held_eq1 = (v.cpu() for v in _heldout(flat.detach(), hidden, hx, hc, ht, hh, cfg))
        better = held < best.cpu() * (1 - cfg.min_delta)
        improved = held < best.cpu()
        with torch.no_grad():
            best_flat[improved.to(dev)] = flat.detach()[improved.to(dev)]
        for j in range(k):
            if improved[j]:
                best_epoch[j], best_train[j] = epoch, float(train_loss[j])
        best_eq1 = torch.where(improved, held_eq1, best_eq1.cpu())
        best = torch.minimum(best.cpu(), held)
        stall = np.where(better.numpy(), 0, stall + 1)
        if cfg.haze_eps is not None and ramp < 1.0:
            stall[:] = 0  # no early stop before the haze term is fully in
        elapsed = time.perf_counter() - t0
        history.append(
            {
                "epoch": epoch,
                "seconds": round(elapsed, 3),
                "train": [float(v) for v in train_loss],
                "heldout": [float(v) for v in held],
                "heldout_eq1": [float(v) for v in held_eq1],
                "lr": float(opt.param_groups[0]["lr"]),
                "revived": now,
            }
        )
        bar.set_postfix(
            train=f"{float(train_loss.mean()):.5f}",
            heldout=f"{float(held.mean()):.5f}",
            heldout_eq1=f"{float(held_eq1.mean()):.5f}",
        )
        if cfg.target_loss is not None and bool((best <= cfg.target_loss).all()):
            stopped = "target_loss"
            break
        if cfg.patience is not None and bool((stall >= cfg.patience).all()):
            stopped = "early_stopping"
            break
        if cfg.time_limit is not None and elapsed >= cfg.time_limit:
            stopped = "time_limit"
            break
    bar.close()
    return FitResult(
        flat=best_flat.detach().cpu(),
        hidden=hidden,
        anisotropic=cfg.anisotropic,
        epochs=epoch,
        best_epoch=best_epoch,
        train_loss=best_train,
        heldout_loss=[float(v) for v in best],
        heldout_eq1=[float(v) for v in best_eq1],
        seconds=time.perf_counter() - t0,
        stopped=stopped,
        history=history,
        revived=revived,
    )
