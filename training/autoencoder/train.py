"""Training loop of the autoencoder: progress bar, checkpoint/resume, JSON report.

Files in ``out_dir``: ``checkpoint.pt`` (model + optimiser + epoch + history, written every
``checkpoint_every`` epochs and at the end; a run with the same config resumes from it),
``autoencoder.pt`` (final model: state dict + config, what ``training.bundle`` loads), and
``report.json`` (config, parameter counts, loss history, timings, test metrics).
"""

from __future__ import annotations

import json
import math
import time
from pathlib import Path

import numpy as np
import torch
from tqdm import tqdm

from training.autoencoder.canonical import canonicalise, fit_reference
from training.autoencoder.config import AEConfig
from training.autoencoder.data import PERMUTATIONS, AEData, permute_flat
from training.autoencoder.metrics import LitPixelLoss
from training.autoencoder.model import NBRDFAutoencoder


def build_model(cfg: AEConfig) -> NBRDFAutoencoder:
    from training.model import n_weights

    model = NBRDFAutoencoder(
        n_weights(cfg.nbrdf_hidden),
        cfg.latent_dim,
        cfg.encoder_hidden,
        cfg.decoder_hidden,
        cfg.encoder_input,
        cfg.n_probes,
        cfg.nbrdf_hidden,
    )
    model.canonical = bool(cfg.canonical)
    model.canonical_scale = bool(cfg.canonical_scale)
    return model


def save_model(model: NBRDFAutoencoder, cfg: AEConfig, path: Path) -> None:
    """Atomic write of {'config', 'state_dict'} (float32 tensors)."""
    tmp = Path(str(path) + ".tmp")
    torch.save({"config": cfg.to_dict(), "state_dict": model.state_dict()}, tmp)
    tmp.replace(path)


def load_model(path: Path) -> tuple[NBRDFAutoencoder, AEConfig]:
    """Read what ``save_model`` wrote; ValueError naming the file if it is not a checkpoint."""
    try:
        blob = torch.load(path, map_location="cpu", weights_only=True)
        conf = dict(blob["config"])
        conf.setdefault("canonical", False)  # checkpoints from before the canonical form
        conf.setdefault("encoder_input", "weights")  # ... and from before the probe encoder
        conf.setdefault("relative_loss", False)
        conf.setdefault("highlight_patch", 0)  # ... and from before the highlight patch
        cfg = AEConfig.from_dict(conf)
        model = build_model(cfg)
        state = dict(blob["state_dict"])
        state.setdefault("reference", torch.zeros_like(model.reference))
        model.load_state_dict(state)
    except Exception as e:  # torch.load raises many kinds (pickle, zip, runtime)
        raise ValueError(f"{path}: not a readable autoencoder checkpoint ({e})") from e
    model.eval()
    return model, cfg


def _lr(cfg: AEConfig, step: int, total: int) -> float:
    warm = min(1.0, (step + 1) / max(1, min(200, total // 10)))  # linear warm-up
    cos = 0.5 * (1 + math.cos(math.pi * min(step / max(total, 1), 1.0)))
    return cfg.lr * warm * (cfg.lr_final_ratio + (1 - cfg.lr_final_ratio) * cos)


class Trainer:
    """Trains ``build_model(cfg)`` on ``data``; ``run()`` returns the report dict."""

    def __init__(self, cfg: AEConfig, data: AEData, out_dir: Path, progress: bool = True):
        cfg.validate()
        self.cfg, self.data, self.out_dir, self.progress = cfg, data, Path(out_dir), progress
        self.out_dir.mkdir(parents=True, exist_ok=True)
        torch.set_num_threads(cfg.threads)
        torch.manual_seed(cfg.seed)
        self.train_names = data.train_names(cfg.extra_data)
        base, test = data.stack(self.train_names), data.stack(data.split["test"])
        reference = np.zeros(base.shape[1], np.float32)
        if cfg.canonical:
            sc = cfg.canonical_scale
            reference = fit_reference(data.stack(data.split["train"]), scale=sc)
            base, test = canonicalise(base, reference, sc), canonicalise(test, reference, sc)
        perms = PERMUTATIONS if cfg.permutations else PERMUTATIONS[:1]
        self.x = torch.from_numpy(np.concatenate([permute_flat(base, p) for p in perms], 0))
        self.x_test = torch.from_numpy(test)
        self.loss_fn = LitPixelLoss(
            cfg.render_size,
            cfg.light_theta_deg,
            (0.0, *cfg.extra_light_phis_deg),
            cfg.nbrdf_hidden,
            patch=cfg.highlight_patch,
            patch_render_size=cfg.highlight_patch_render_size,
            patch_weight=cfg.highlight_patch_weight,
        )
        with torch.no_grad():
            self.target = self.loss_fn.images(self.x)
            self.target_test = self.loss_fn.images(self.x_test)
        self.model = build_model(cfg)
        self.model.set_normalisation(self.x)
        self.model.reference.copy_(torch.from_numpy(reference))
        self.opt = torch.optim.AdamW(
            self.model.parameters(), lr=cfg.lr, weight_decay=cfg.weight_decay
        )
        self.epoch = 0
        self.history: list[dict] = []
        self.elapsed = 0.0

    @property
    def ckpt_path(self) -> Path:
        return self.out_dir / "checkpoint.pt"

    def save_checkpoint(self) -> None:
        tmp = self.out_dir / "checkpoint.pt.tmp"
        torch.save(
            {
                "config": self.cfg.to_dict(),
                "model": self.model.state_dict(),
                "opt": self.opt.state_dict(),
                "epoch": self.epoch,
                "history": self.history,
                "elapsed": self.elapsed,
                "rng": torch.get_rng_state(),
            },
            tmp,
        )
        tmp.replace(self.ckpt_path)

    def try_resume(self) -> bool:
        """Load ``checkpoint.pt`` if present and made with the same config."""
        if not self.ckpt_path.exists():
            return False
        blob = torch.load(self.ckpt_path, map_location="cpu", weights_only=False)
        if blob["config"] != self.cfg.to_dict():
            raise ValueError(
                f"{self.ckpt_path} was written with a different config; use a new --out "
                "folder or --no-resume"
            )
        self.model.load_state_dict(blob["model"])
        self.opt.load_state_dict(blob["opt"])
        self.epoch, self.history = blob["epoch"], blob["history"]
        self.elapsed = blob.get("elapsed", 0.0)
        torch.set_rng_state(blob["rng"])
        return True

    def batch_loss(self, idx: torch.Tensor, noise: float) -> torch.Tensor:
        x = self.x[idx]
        if self.cfg.loss == "weights":
            pred = self.model.decode_standardised(self.model.encode(x, noise))
            return ((pred - self.model.standardise(x)) ** 2).mean()
        target = self.target[idx]
        m = int(round(self.cfg.mixup * len(idx)))
        if m > 0:
            j = torch.randint(0, len(self.x), (m,))
            u = torch.rand(m, 1)
            blend = (1 - u) * x[:m] + u * self.x[j]
            with torch.no_grad():
                blend_target = self.loss_fn.images(blend)
                # keep blends no brighter than 1.5 x the brighter parent (some blow up)
                peak = torch.maximum(target[:m].amax((1, 2)), self.target[j].amax((1, 2)))
                ok = blend_target.amax((1, 2)) <= 1.5 * peak
            blend = torch.where(ok[:, None], blend, x[:m])
            blend_target = torch.where(ok[:, None, None], blend_target, target[:m])
            x, target = torch.cat([blend, x[m:]]), torch.cat([blend_target, target[m:]])
        pred = self.model.decode(self.model.encode(x, noise))
        return self.loss_fn.loss(self.loss_fn.images(pred), target, self.cfg.relative_loss)

    @torch.no_grad()
    def image_loss(self, x: torch.Tensor, target: torch.Tensor) -> float:
        self.model.eval()
        out = self.loss_fn.loss(self.loss_fn.images(self.model(x)), target).item()
        self.model.train()
        return out

    def run(self, resume: bool = True) -> dict:
        cfg = self.cfg
        resumed = resume and self.try_resume()
        n = len(self.x)
        steps_per_epoch = math.ceil(n / cfg.batch_size)
        total = cfg.epochs * steps_per_epoch
        gen = torch.Generator()
        bar = tqdm(
            total=cfg.epochs,
            initial=self.epoch,
            desc=f"train-ae ({cfg.loss} loss)",
            disable=not self.progress,
        )
        self.model.train()
        t0 = time.perf_counter() - self.elapsed
        while self.epoch < cfg.epochs:
            gen.manual_seed(cfg.seed * 100_003 + self.epoch)  # order depends on the epoch only
            perm = torch.randperm(n, generator=gen)
            running = 0.0
            for s in range(steps_per_epoch):
                step = self.epoch * steps_per_epoch + s
                for g in self.opt.param_groups:
                    g["lr"] = _lr(cfg, step, total)
                idx = perm[s * cfg.batch_size : (s + 1) * cfg.batch_size]
                loss = self.batch_loss(idx, cfg.input_noise)
                if not torch.isfinite(loss):
                    raise FloatingPointError(f"non-finite loss at epoch {self.epoch}")
                self.opt.zero_grad()
                loss.backward()
                torch.nn.utils.clip_grad_norm_(self.model.parameters(), cfg.grad_clip)
                self.opt.step()
                running += loss.item() * len(idx)
            self.epoch += 1
            rec = {"epoch": self.epoch, "train_loss": running / n}
            if self.epoch % cfg.eval_every == 0 or self.epoch == cfg.epochs:
                rec["test_image_loss"] = self.image_loss(self.x_test, self.target_test)
                rec["train_image_loss"] = self.image_loss(self.x, self.target)
            self.history.append(rec)
            self.elapsed = time.perf_counter() - t0
            bar.update(1)
            bar.set_postfix(loss=f"{rec['train_loss']:.3g}")
            if self.epoch % cfg.checkpoint_every == 0 or self.epoch == cfg.epochs:
                self.save_checkpoint()
        bar.close()
        self.model.eval()
        save_model(self.model, cfg, self.out_dir / "autoencoder.pt")
        report = {
            "config": cfg.to_dict(),
            "parameters": self.model.parameter_counts(),
            "n_train_materials": len(self.train_names),
            "n_train_samples": n,
            "n_test_materials": len(self.x_test),
            "resumed": bool(resumed),
            "train_seconds": round(self.elapsed, 1),
            "final": self.history[-1] if self.history else {},
            "history": self.history,
        }
        (self.out_dir / "report.json").write_text(json.dumps(report, indent=1) + "\n")
        return report


def encode_numpy(model: NBRDFAutoencoder, flat: np.ndarray) -> np.ndarray:
    """(K, 675) raw weights -> (K, latent), canonicalised first when the model says so."""
    flat = np.asarray(flat, np.float32)
    if model.canonical:
        flat = canonicalise(
            flat.reshape(-1, flat.shape[-1]), model.reference.numpy(), model.canonical_scale
        )
    with torch.no_grad():
        return model.encode(torch.as_tensor(np.asarray(flat, np.float32))).numpy()


def decode_numpy(model: NBRDFAutoencoder, latent: np.ndarray) -> np.ndarray:
    with torch.no_grad():
        return model.decode(torch.as_tensor(np.asarray(latent, np.float32))).numpy()
