"""The evaluation protocol (docs/evaluation.md): image metrics on sphere renders and BRDF-space
errors, model against reference, both given as ``fr(wi, wo) -> (N, 3)`` numpy BRDFs.

Images (``training.render``, float64): a size x size sphere lit by one directional light of unit
irradiance at each inclination of ``light_thetas_deg`` (azimuth 0, camera at +z; 80 deg is
grazing) and by the procedural environment. Each linear image is mapped to display values by
``to_display`` (clip to [0, 1], gamma 1/2.2); MAE, RMSE and SSIM (scikit-image,
``data_range=1``, ``channel_axis=-1``, default 7x7 window) are taken over the whole image
(background included, as in the paper's renders) and averaged over the views.

BRDF space: the paper's Eq. 1, mean |log(1 + f_ref cos_i) - log(1 + f_model cos_i)| over
``brdf_samples`` fresh pairs (Rusinkiewicz sampling, seed ``brdf_seed``, never a training
seed) and, separately, over uniform hemisphere pairs; the hemisphere error is also binned by
theta_i in 10 degree bins (paper Fig. 7: where fits fail at grazing angles).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np
import torch

from training.brdf import BRDF
from training.loss import eq1_error


@dataclass(frozen=True)
class ProtocolConfig:
    size: int = 128
    """render width = height in pixels"""
    light_thetas_deg: tuple[float, ...] = (0.0, 30.0, 60.0, 80.0)
    """directional light inclinations (from the view axis +z), incl. grazing"""
    environment: bool = True
    """also render under the procedural environment (``training.render``)"""
    env_samples: int = 256
    """cosine-weighted directions per pixel for the environment (fixed, seeded)"""
    brdf_samples: int = 200_000
    """fresh direction pairs for the BRDF-space errors"""
    brdf_seed: int = 987_654_321
    """seed of those pairs (training uses the fit seed and seed + 1000003)"""
    theta_i_bins_deg: int = 10
    """width of the theta_i bins of the BRDF-space error"""

    def views(self) -> list[str]:
        out = [f"dir_{t:g}" for t in self.light_thetas_deg]
        return out + (["env"] if self.environment else [])


def torch_fr(brdf: BRDF):
    """numpy BRDF -> ``training.render`` FrFn (float64 tensors)."""

    def fr(wi: torch.Tensor, wo: torch.Tensor) -> torch.Tensor:
        out = brdf.fr(wi.detach().cpu().numpy().astype(np.float64), wo.detach().cpu().numpy())
        out = np.asarray(out, dtype=np.float64)
        if out.shape != (wi.shape[0], 3):
            raise ValueError(f"{getattr(brdf, 'name', 'brdf')}: fr returned shape {out.shape}")
        return torch.from_numpy(np.nan_to_num(out, nan=0.0, posinf=0.0))

    return fr


def render_views(brdf: BRDF, cfg: ProtocolConfig) -> dict[str, np.ndarray]:
    """view name -> (size, size, 3) linear radiance."""
    from training.render import render_directional, render_environment, sphere_geometry

    geom = sphere_geometry(cfg.size, torch.float64)
    fr = torch_fr(brdf)
    out = {}
    for t in cfg.light_thetas_deg:
        out[f"dir_{t:g}"] = render_directional(fr, geom, t, 0.0).numpy()
    if cfg.environment:
        out["env"] = render_environment(fr, geom, cfg.env_samples).numpy()
    return out


def display(img: np.ndarray) -> np.ndarray:
    return np.clip(img, 0.0, 1.0) ** (1 / 2.2)


def image_metrics(model_img: np.ndarray, ref_img: np.ndarray) -> dict[str, float]:
    """Display-space MAE, RMSE, SSIM of two (H, W, 3) linear images."""
    from skimage.metrics import structural_similarity

    a, b = display(model_img), display(ref_img)
    diff = a - b
    ssim = structural_similarity(a, b, channel_axis=-1, data_range=1.0)
    return {
        "mae": float(np.abs(diff).mean()),
        "rmse": float(np.sqrt((diff**2).mean())),
        "ssim": float(ssim),
    }


def brdf_errors(model: BRDF, ref: BRDF, cfg: ProtocolConfig) -> dict[str, Any]:
    """Eq. 1 on fresh Rusinkiewicz and hemisphere pairs, the latter binned by theta_i."""
    from training.fit.dataset import evaluate_source
    from training.fit.sampling import sample_directions

    aniso = bool(getattr(ref, "anisotropic", False) or getattr(model, "anisotropic", False))
    out: dict[str, Any] = {}
    for sampling in ("rusinkiewicz", "hemisphere"):
        wi, wo = sample_directions(cfg.brdf_samples, sampling, cfg.brdf_seed, aniso)
        f_ref, ok = evaluate_source(ref, wi, wo)
        f_mod = np.asarray(model.fr(wi[ok], wo[ok]), dtype=np.float64)
        wi, c = wi[ok], wi[ok, 2:3]
        err = eq1_error(f_mod, f_ref[ok], c).mean(-1)  # (N,)
        out["log_l1" if sampling == "rusinkiewicz" else "log_l1_hemisphere"] = float(err.mean())
        if sampling == "hemisphere":
            theta_i = np.degrees(np.arccos(np.clip(wi[:, 2], -1, 1)))
            w = cfg.theta_i_bins_deg
            edges = np.arange(0, 90 + w, w)
            idx = np.clip(np.digitize(theta_i, edges) - 1, 0, len(edges) - 2)
            out["by_theta_i"] = [
                {
                    "theta_i_deg": [float(edges[j]), float(edges[j + 1])],
                    "log_l1": float(err[idx == j].mean()) if (idx == j).any() else None,
                    "n": int((idx == j).sum()),
                }
                for j in range(len(edges) - 1)
            ]
    return out


def evaluate(
    model: BRDF, ref: BRDF, cfg: ProtocolConfig | None = None, ref_views: dict | None = None
) -> dict[str, Any]:
    """Full protocol; ``ref_views`` (from ``render_views``) skips re-rendering the reference."""
    cfg = cfg or ProtocolConfig()
    ref_views = ref_views or render_views(ref, cfg)
    mod_views = render_views(model, cfg)
    images = {v: image_metrics(mod_views[v], ref_views[v]) for v in cfg.views()}
    space = brdf_errors(model, ref, cfg)
    summary = {k: float(np.mean([m[k] for m in images.values()])) for k in ("mae", "rmse", "ssim")}
    directional = [m for v, m in images.items() if v.startswith("dir_")]
    if directional:
        summary["ssim_directional"] = float(np.mean([m["ssim"] for m in directional]))
    if "env" in images:
        summary["ssim_env"] = images["env"]["ssim"]
    summary["log_l1"] = space["log_l1"]
    summary["log_l1_hemisphere"] = space["log_l1_hemisphere"]
    return {"protocol": cfg.__dict__, "images": images, "summary": summary, "brdf_space": space}
