"""Sphere renders for the image loss and the image metrics of the AE / PCA comparison.

Evaluation protocol (``docs/evaluation.md``; figures in ``docs/results.md``): each material
is rendered with ``training.render.render_directional`` on a 64 x 64 sphere, directional
light at theta_l = 45 deg (phi_l = 0), exposure 1; the reference is the render of the
original released NBRDF. Images are display-tonemapped (``to_display``: clip to [0, 1], gamma
2.2) and compared over the whole square image (black background included, as the paper's
renders): MAE, RMSE, and SSIM (scikit-image ``structural_similarity``, data_range=1,
channel_axis=-1, default 7 x 7 window).
"""

from __future__ import annotations

import functools
import math

import numpy as np
import torch
from torch import Tensor

from training.render import (
    nbrdf_fr,
    render_directional,
    sphere_geometry,
    to_display,
    tonemap_gamma,
)


class SphereRenderer:
    """Renders K flat NBRDFs (K, P) -> (K, size, size, 3) linear radiance, differentiably."""

    def __init__(
        self,
        size: int = 64,
        light_theta_deg: float = 45.0,
        light_phis_deg: tuple[float, ...] = (0.0,),
        hidden: tuple[int, ...] = (21, 21),
    ):
        self.size = size
        self.geometry = sphere_geometry(size)
        self.light_theta_deg = light_theta_deg
        self.light_phis_deg = tuple(light_phis_deg)
        self.hidden = hidden

    def render(self, flat: Tensor, phi_deg: float = 0.0) -> Tensor:
        fr = nbrdf_fr(flat, self.hidden)
        return render_directional(fr, self.geometry, self.light_theta_deg, phi_deg)

    def render_all(self, flat: Tensor) -> Tensor:
        """(K, P) -> (K, L, size, size, 3), one image per light azimuth."""
        return torch.stack([self.render(flat, p) for p in self.light_phis_deg], 1)

    def loss_images(self, flat: Tensor) -> Tensor:
        """Gamma-tonemapped renders (the paper's loss space), (K, L, size, size, 3)."""
        return tonemap_gamma(self.render_all(flat))

    @torch.no_grad()
    def render_numpy(self, flat: np.ndarray, chunk: int = 64) -> np.ndarray:
        """(K, P) numpy -> (K, size, size, 3) float32 linear renders at the first light."""
        t = torch.as_tensor(np.asarray(flat, dtype=np.float32))
        out = [
            self.render(t[i : i + chunk], self.light_phis_deg[0]) for i in range(0, len(t), chunk)
        ]
        return torch.cat(out, 0).numpy()


def image_metrics(pred_linear: np.ndarray, ref_linear: np.ndarray) -> dict[str, np.ndarray]:
    """(K, H, W, 3) linear renders -> per-material 'mae', 'rmse', 'ssim' (K,) on display images."""
    from skimage.metrics import structural_similarity

    pred = to_display(torch.as_tensor(np.nan_to_num(pred_linear, nan=0.0, posinf=1.0))).numpy()
    ref = to_display(torch.as_tensor(ref_linear)).numpy()
    diff = pred.astype(np.float64) - ref
    mae = np.abs(diff).mean(axis=(1, 2, 3))
    rmse = np.sqrt((diff**2).mean(axis=(1, 2, 3)))
    ssim = np.array(
        [
            structural_similarity(p, r, data_range=1.0, channel_axis=-1)
            for p, r in zip(pred.astype(np.float64), ref.astype(np.float64))
        ]
    )
    return {"mae": mae, "rmse": rmse, "ssim": ssim}


def summarise(metrics: dict[str, np.ndarray], names: list[str]) -> dict:
    """Mean / std / per-material values of each metric, JSON-ready."""
    out: dict = {}
    for key, vals in metrics.items():
        out[key] = {"mean": float(np.mean(vals)), "std": float(np.std(vals))}
    out["per_material"] = {
        n: {k: float(v[i]) for k, v in metrics.items()} for i, n in enumerate(names)
    }
    return out


RELATIVE_FLOOR = 1e-2
"""floor of the per-material normaliser of the relative image loss (mean squared display value)"""


class LitPixelLoss:
    """The image loss restricted to the lit pixels: equal to the MSE of
    ``tonemap_gamma(render_directional(...))`` over whole images (unlit and background pixels
    are 1e-12 ^ (1/2.2) in both images and add nothing) but several times faster.

    ``images(flat)``: (K, P) -> (K, L * N_lit [+ patch ** 2], 3) tonemapped radiance of the lit
    pixels for the L light azimuths, then (``patch`` > 0) the highlight patch;
    ``per_material(pred, target)`` divides each view by its full image size.

    Highlight patch (``patch`` > 0): a ``patch`` x ``patch`` pixel window of a
    ``patch_render_size`` px render of the same sphere under the first light, centred on the
    pixel whose normal is the half vector of light and camera (the mirror highlight). At 64 px
    one pixel spans about 2.8 degrees of normal, so lobes narrower than that (Blinn-Phong
    exponents above about 400) look alike; at 512 px a pixel spans about 0.24 degrees. Its MSE
    (normalised by the window's pixel count; relative like the main view when ``relative``) is
    added with weight ``patch_weight``."""

    def __init__(
        self,
        size: int = 64,
        light_theta_deg: float = 45.0,
        light_phis_deg: tuple[float, ...] = (0.0,),
        hidden: tuple[int, ...] = (21, 21),
        patch: int = 0,
        patch_render_size: int = 512,
        patch_weight: float = 1.0,
    ):
        from training.conventions import directions_to_network_input
        from training.render import light_direction

        geom = sphere_geometry(size)
        wo = geom.to_local(torch.tensor([0.0, 0.0, 1.0]))
        xs, coss = [], []
        for phi in light_phis_deg:
            wi = geom.to_local(light_direction(light_theta_deg, phi))
            lit = (wi[:, 2] > 0) & (wo[:, 2] > 0)
            xs.append(directions_to_network_input(wi[lit], wo[lit]).float())
            coss.append(wi[lit, 2].float())
        self.n_main = int(sum(len(x) for x in xs))
        self.patch, self.patch_weight = int(patch), float(patch_weight)
        if self.patch > 0:
            x_p, cos_p = highlight_patch_inputs(
                self.patch, patch_render_size, light_theta_deg, light_phis_deg[0]
            )
            xs.append(x_p)
            coss.append(cos_p)
        self.x = torch.cat(xs, 0)  # (L * N_lit [+ patch ** 2], 6)
        self.cos = torch.cat(coss, 0)[:, None]
        self.hidden = hidden
        self.norm = len(light_phis_deg) * size * size * 3
        self.patch_norm = max(self.patch, 1) ** 2 * 3

    def images(self, flat: Tensor) -> Tensor:
        return tonemap_gamma(shared_input_forward(flat, self.x, self.hidden) * self.cos)

    def per_material(self, pred: Tensor, target: Tensor, relative: bool = False) -> Tensor:
        """(K,) whole-image MSE per material (plus the weighted patch MSE). ``relative``: each
        view's MSE is divided by its target's mean squared (tonemapped) value plus
        ``RELATIVE_FLOOR``, so dark materials weigh as much as bright ones (SSIM is averaged
        per material)."""
        if self.patch == 0:
            return self._mse(pred, target, self.norm, relative)
        m = self.n_main
        per = self._mse(pred[:, :m], target[:, :m], self.norm, relative)
        patch = self._mse(pred[:, m:], target[:, m:], self.patch_norm, relative)
        return per + self.patch_weight * patch

    @staticmethod
    def _mse(pred: Tensor, target: Tensor, norm: float, relative: bool) -> Tensor:
        per = ((pred - target) ** 2).flatten(1).sum(1) / norm
        if relative:
            per = per / ((target**2).flatten(1).sum(1) / norm + RELATIVE_FLOOR)
        return per

    def loss(self, pred: Tensor, target: Tensor, relative: bool = False) -> Tensor:
        """Mean over materials of ``per_material``."""
        return self.per_material(pred, target, relative).mean()


@functools.lru_cache(maxsize=8)
def highlight_patch_inputs(
    patch: int, render_size: int, light_theta_deg: float, light_phi_deg: float = 0.0
) -> tuple[Tensor, Tensor]:
    """Network inputs (patch ** 2, 6) and cos theta_i (patch ** 2,) of the ``patch`` x ``patch``
    pixel window of a ``render_size`` px sphere render (``training.render`` geometry, camera on
    +z) centred on the pixel whose normal is the half vector of the light and the camera.
    Pixels off the sphere or unlit get cos = 0 (radiance 0, like the background). Cached (the
    geometry of a 512 px render takes about 60 ms): callers must not modify the tensors."""
    from training.conventions import directions_to_network_input
    from training.render import light_direction

    if not 1 <= patch <= render_size:
        raise ValueError(f"patch must be in [1, {render_size}], got {patch}")
    light = light_direction(light_theta_deg, light_phi_deg).double()
    h = light + torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64)
    h = h / h.norm()
    geom = sphere_geometry(render_size, torch.float64)
    # pixel (row i, column j) has x = (j + 0.5) / size * 2 - 1, y = 1 - (i + 0.5) / size * 2
    cj = int(math.floor((float(h[0]) + 1) / 2 * render_size))
    ci = int(math.floor((1 - float(h[1])) / 2 * render_size))
    lo_j, lo_i = cj - patch // 2, ci - patch // 2
    rows, cols = torch.nonzero(geom.mask, as_tuple=True)
    inside = (cols >= lo_j) & (cols < lo_j + patch) & (rows >= lo_i) & (rows < lo_i + patch)
    wi = geom.to_local(light)[inside]
    wo = geom.to_local(torch.tensor([0.0, 0.0, 1.0], dtype=torch.float64))[inside]
    cos_i = wi[:, 2]
    ok = (cos_i > 0) & (wo[:, 2] > 0)
    x = torch.zeros(patch * patch, 6, dtype=torch.float32)
    cos = torch.zeros(patch * patch, dtype=torch.float32)
    slot = (rows[inside] - lo_i) * patch + (cols[inside] - lo_j)
    x[slot[ok]] = directions_to_network_input(wi[ok], wo[ok]).float()
    cos[slot[ok]] = cos_i[ok].float()
    return x, cos


def shared_input_forward(flat: Tensor, x: Tensor, hidden: tuple[int, ...] = (21, 21)) -> Tensor:
    """``training.model.batched_forward`` for one input set shared by all K networks:
    (K, P) flat, x (N, 6) -> (K, N, 3) f_r. The first layer is one einsum (about 2x faster)."""
    from training.model import expm1_relu, unflatten

    layers = unflatten(flat, hidden)
    w1, b1 = layers[0]
    h = torch.einsum("ni,koi->kno", x, w1) + b1[:, None]
    for w, b in layers[1:]:
        h = torch.baddbmm(b[:, None], torch.relu(h), w.transpose(1, 2))
    return expm1_relu(h)
