"""The latent -> sampling-parameters predictor (paper Sec. 3.3 / 4.4).

A small MLP maps a material's 32-D autoencoder latent to the two parameters of each sampling
model: (log10 exponent, weight) of Blinn-Phong and (log10 alpha, weight) of GGX. Trained on
the fitted labels (``is_labels.json``) of the autoencoder's MERL training split with an MSE on
standardised targets (weights mapped through a sigmoid into [0, W_MAX]); reported on the test
split. Checkpoint ``importance_sampling.pt``: {'config', 'state_dict', 'latent_mean',
'latent_std', 'target_mean', 'target_std', 'train_names', 'test_names'}.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from pathlib import Path

import numpy as np
import torch
from torch import Tensor, nn

from training.importance.samplers import ALPHA_RANGE, W_MAX

TARGETS = ("phong.log10_exponent", "phong.weight", "ggx.log10_alpha", "ggx.weight")
EXPONENT_CLIP = (1.0, 20000.0)
"""predicted Blinn-Phong exponents are clipped into this range (the label search range)"""


@dataclass
class PredictorConfig:
    """Architecture and training of the predictor."""

    hidden: tuple[int, ...] = (64, 64)
    """hidden widths of the MLP 32 -> ... -> 4"""
    epochs: int = 3000
    """full-batch Adam steps"""
    lr: float = 3e-3
    """Adam learning rate (cosine-decayed to 1 %)"""
    weight_decay: float = 1e-3
    """AdamW weight decay"""
    latent_noise: float = 0.05
    """std of Gaussian noise added to standardised latents during training"""
    seed: int = 0
    """torch seed"""

    def to_dict(self) -> dict:
        return asdict(self)


class ISPredictor(nn.Module):
    """latent (K, 32) -> raw outputs (K, 4) in standardised target space."""

    def __init__(self, latent_dim: int = 32, hidden: tuple[int, ...] = (64, 64)):
        super().__init__()
        widths = (latent_dim, *hidden)
        layers: list[nn.Module] = []
        for a, b in zip(widths[:-1], widths[1:]):
            layers += [nn.Linear(a, b), nn.SiLU()]
        layers.append(nn.Linear(widths[-1], len(TARGETS)))
        self.net = nn.Sequential(*layers)

    def forward(self, z: Tensor) -> Tensor:
        return self.net(z)


def labels_to_targets(labels: dict, names: list[str]) -> np.ndarray:
    """(K, 4) targets: log10 exponent, weight, log10 alpha, weight."""
    rows = []
    for n in names:
        e = labels[n]
        rows.append(
            [
                math.log10(e["phong"]["exponent"]),
                e["phong"]["weight"],
                math.log10(e["ggx"]["alpha"]),
                e["ggx"]["weight"],
            ]
        )
    return np.asarray(rows, dtype=np.float64)


def targets_to_params(t: np.ndarray) -> list[dict]:
    """(K, 4) targets -> [{'phong': {...}, 'ggx': {...}}], clipped into the valid ranges."""
    out = []
    for row in np.clip(np.asarray(t, dtype=np.float64), -30.0, 30.0):
        out.append(
            {
                "phong": {
                    "exponent": float(np.clip(10 ** row[0], *EXPONENT_CLIP)),
                    "weight": float(np.clip(row[1], 0.0, W_MAX)),
                },
                "ggx": {
                    "alpha": float(np.clip(10 ** row[2], *ALPHA_RANGE)),
                    "weight": float(np.clip(row[3], 0.0, W_MAX)),
                },
            }
        )
    return out


class Predictor:
    """A trained predictor with its normalisation; ``predict(latents (K, 32))`` -> params."""

    def __init__(self, state: dict):
        cfg = PredictorConfig(
            **{k: tuple(v) if k == "hidden" else v for k, v in state["config"].items()}
        )
        self.config = cfg
        self.latent_mean = np.asarray(state["latent_mean"]).astype(np.float32)
        self.latent_std = np.asarray(state["latent_std"]).astype(np.float32)
        self.target_mean = np.asarray(state["target_mean"]).astype(np.float64)
        self.target_std = np.asarray(state["target_std"]).astype(np.float64)
        self.model = ISPredictor(len(self.latent_mean), cfg.hidden)
        self.model.load_state_dict(state["state_dict"])
        self.model.eval()
        self.state = state

    @property
    def latent_dim(self) -> int:
        return len(self.latent_mean)

    def predict_targets(self, latents: np.ndarray) -> np.ndarray:
        from training.bundle import check_latents

        z = check_latents(latents, self.latent_dim)
        with torch.no_grad():
            x = torch.from_numpy((z - self.latent_mean) / self.latent_std)
            raw = self.model(x)
            if self.state.get("loss") == "variance":  # the soft ranges it was trained with
                tm = torch.tensor(self.target_mean, dtype=torch.float32)
                ts = torch.tensor(self.target_std, dtype=torch.float32)
                e, wp, al, wg = _params_from_raw(raw, tm, ts)
                out = torch.stack([torch.log10(e), wp, torch.log10(al), wg], -1)
                return out.double().numpy()
            raw = raw.double().numpy()
        return raw * self.target_std + self.target_mean

    def predict(self, latents: np.ndarray) -> list[dict]:
        """(K, 32) -> [{'phong': {'exponent', 'weight'}, 'ggx': {'alpha', 'weight'}}]."""
        return targets_to_params(self.predict_targets(latents))


def train(latents: np.ndarray, targets: np.ndarray, cfg: PredictorConfig) -> dict:
    """Fit the MLP on (K, 32) latents and (K, 4) targets -> checkpoint state dict."""
    torch.manual_seed(cfg.seed)
    lm, ls = latents.mean(0), latents.std(0) + 1e-6
    tm, ts = targets.mean(0), targets.std(0) + 1e-6
    x = torch.from_numpy(((latents - lm) / ls).astype(np.float32))
    y = torch.from_numpy(((targets - tm) / ts).astype(np.float32))
    model = ISPredictor(latents.shape[1], cfg.hidden)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, cfg.epochs, eta_min=cfg.lr * 0.01)
    for _ in range(cfg.epochs):
        noisy = x + cfg.latent_noise * torch.randn_like(x)
        loss = ((model(noisy) - y) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
    return _checkpoint(model, cfg, lm, ls, tm, ts, loss)


def _checkpoint(model, cfg, lm, ls, tm, ts, loss, loss_kind: str | None = None) -> dict:
    """The saved state of a trained predictor: weights, config and the standardisations."""
    out = {
        "config": cfg.to_dict(),
        "state_dict": model.state_dict(),
        "latent_mean": torch.from_numpy(lm.astype(np.float32)),
        "latent_std": torch.from_numpy(ls.astype(np.float32)),
        "target_mean": torch.from_numpy(tm.astype(np.float64)),
        "target_std": torch.from_numpy(ts.astype(np.float64)),
        "final_train_loss": float(loss.detach()),
    }
    if loss_kind:
        out["loss"] = loss_kind
    return out


def load_predictor(path: Path | None = None) -> Predictor:
    """Load ``importance_sampling.pt`` (default: the default bundle's); clear errors."""
    from training.paths import BUNDLE_DIR

    path = Path(path) if path else BUNDLE_DIR / "importance_sampling.pt"
    if not path.is_file():
        raise FileNotFoundError(f"no importance-sampling predictor at {path}; run `nbrdf train-is`")
    try:
        state = torch.load(path, map_location="cpu", weights_only=True)
        return Predictor(state)
    except Exception as e:  # noqa: BLE001 - any unreadable checkpoint is one clear error
        raise ValueError(f"cannot load the importance-sampling predictor {path}: {e}") from e


def _params_from_raw(raw: Tensor, tm: Tensor, ts: Tensor) -> tuple[Tensor, ...]:
    """Raw outputs (K, 4) in standardised target space -> (exponent, w_phong, alpha, w_ggx),
    each (K,), softly kept inside the valid ranges (so gradients never vanish at a clip)."""
    t = raw * ts + tm
    lo_e, hi_e = math.log10(EXPONENT_CLIP[0]), math.log10(EXPONENT_CLIP[1])
    lo_a, hi_a = math.log10(ALPHA_RANGE[0]), math.log10(ALPHA_RANGE[1])
    log_e = lo_e + (hi_e - lo_e) * torch.sigmoid((t[:, 0] - (lo_e + hi_e) / 2) * 4 / (hi_e - lo_e))
    log_a = lo_a + (hi_a - lo_a) * torch.sigmoid((t[:, 2] - (lo_a + hi_a) / 2) * 4 / (hi_a - lo_a))
    w_p = t[:, 1].clamp(1e-4, W_MAX)
    w_g = t[:, 3].clamp(1e-4, W_MAX)
    return 10**log_e, w_p, 10**log_a, w_g


def train_variance(
    latents: np.ndarray,
    g: np.ndarray,
    fast,
    q: Tensor,
    anchor: np.ndarray,
    cfg: PredictorConfig,
    batch: int = 64,
    anchor_weight: float = 0.05,
) -> dict:
    """Fit the MLP by minimising the label objective itself: mean over materials of
    log J(predicted parameters) for Phong and GGX (``training.importance.labels``), on latents
    (N, 32) with their integrands g (N, V, M) at the fixed directions of ``fast``/``q``; a small
    MSE to the fitted ``anchor`` targets (N, 4) (rows of NaN = no label) keeps the outputs in
    the labels' parametrisation. Returns a checkpoint state like ``train``."""
    torch.manual_seed(cfg.seed)
    lm, ls = latents.mean(0), latents.std(0) + 1e-6
    ok_rows = ~np.isnan(anchor).any(1)
    tm, ts = anchor[ok_rows].mean(0), anchor[ok_rows].std(0) + 1e-6
    x = torch.from_numpy(((latents - lm) / ls).astype(np.float32))
    y = torch.from_numpy(np.nan_to_num((anchor - tm) / ts).astype(np.float32))
    has = torch.from_numpy(ok_rows)
    gt = torch.from_numpy(np.asarray(g, dtype=np.float32))
    qf = q.float()
    mean = (gt / qf).mean(-1)  # (N, V)
    okv = (mean > 1e-10).float()
    a = gt * gt / qf  # (N, V, M)
    lobes = {k: getattr(fast, k).float() for k in ("log_hz", "inv_2norm", "hz2", "hz_pos", "cos")}
    woz = fast.woz.float()
    tm_t, ts_t = torch.tensor(tm, dtype=torch.float32), torch.tensor(ts, dtype=torch.float32)
    model = ISPredictor(latents.shape[1], cfg.hidden)
    opt = torch.optim.AdamW(model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, cfg.epochs, eta_min=cfg.lr * 0.01)

    def log_j(idx: Tensor, shape: Tensor, w: Tensor, model_name: str) -> Tensor:
        s = shape[:, None, None]
        if model_name == "phong":
            lobe = (s + 1) * torch.exp(s * lobes["log_hz"]) / (2 * math.pi) * lobes["inv_2norm"]
        else:
            a2 = s * s
            d = a2 / (math.pi * (lobes["hz2"] * (a2 - 1) + 1) ** 2)
            lobe = lobes["hz_pos"] * d / (2 * (woz + torch.sqrt(a2 + (1 - a2) * woz**2)))
        p = w[:, None, None] * lobe + (1 - w[:, None, None]) * lobes["cos"]
        second = (a[idx] / p.clamp(min=1e-30)).mean(-1)
        rv = (second / mean[idx].clamp(min=1e-10) ** 2 - 1).clamp(min=1e-6)
        j = (rv * okv[idx]).sum(-1) / okv[idx].sum(-1).clamp(min=1)
        return torch.log(j)

    n = len(x)
    for _ in range(cfg.epochs):
        idx = torch.randint(0, n, (min(batch, n),))
        raw = model(x[idx] + cfg.latent_noise * torch.randn_like(x[idx]))
        e, wp, al, wg = _params_from_raw(raw, tm_t, ts_t)
        loss = log_j(idx, e, wp, "phong").mean() + log_j(idx, al, wg, "ggx").mean()
        h = has[idx]
        if h.any():
            loss = loss + anchor_weight * ((raw[h] - y[idx][h]) ** 2).mean()
        opt.zero_grad()
        loss.backward()
        opt.step()
        sched.step()
    return _checkpoint(model, cfg, lm, ls, tm, ts, loss, loss_kind="variance")
