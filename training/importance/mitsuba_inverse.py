"""Recover a material by inverse rendering in Mitsuba 3: the latent of one material, decoded by
the bundle's torch decoder inside the ``nbrdf`` plugin, optimised with Adam through a ``prb``
render until the sphere looks like a target rendered from another material's own network.

    from training.importance.mitsuba_inverse import InverseConfig, recover_latent
    run = recover_latent(InverseConfig(target="gold-metallic-paint", start="blue-acrylic"))
    run.errors            # relative RMSE to the target image, before each step and at the end

Image error: ``rel_rmse(img, target) = sqrt(mean((img - target)^2) / mean(target^2))`` over
the whole film (RGB, linear), each image rendered with a fresh seed at ``spp``; the target at
``target_spp`` from the target's bundle latent (``target_from="latent"``, reachable) or its
fitted network (``"network"``: the decoder's reconstruction error, a relative RMSE of about
0.7 on this sphere for gold-metallic-paint, stays in the error).
"""

from __future__ import annotations

import tempfile
import time
from dataclasses import asdict, dataclass, field
from pathlib import Path

import numpy as np

LIGHTS = (((-0.5, -0.3, -1.0), 3.0),)
"""(direction the light travels, world frame; irradiance, white) of the directional lights.
One light: integrators pick one emitter per sample, so a second light makes 4-spp renders
noisy (each pixel sees one light or the other); with one, the only noise is pixel jitter."""


@dataclass
class InverseConfig:
    target: str = "gold-metallic-paint"
    """library material rendered as the target (its fitted network)"""
    start: str = "blue-acrylic"
    """bundle material whose latent the optimisation starts from"""
    target_from: str = "latent"
    """'latent': the target's bundle latent, decoded (reachable: the error can go to 0);
    'network': its fitted network (the decoder's reconstruction error stays in the error)"""
    size: int = 32
    """film width and height, pixels"""
    spp: int = 4
    """samples per pixel of each optimisation render"""
    target_spp: int = 64
    steps: int = 40
    """Adam steps"""
    lr: float = 0.15
    """Adam learning rate on the latent (latents have a spread of about 1 per dimension)"""
    seed: int = 0


@dataclass
class InverseRun:
    config: InverseConfig
    errors: list[float]
    """relative RMSE to the target: before step 1, ..., after the last step (steps + 1)"""
    latent: np.ndarray
    """(32,) the latent reached"""
    seconds: float
    image: np.ndarray = field(repr=False)
    """(size, size, 3) the last render"""
    target_image: np.ndarray = field(repr=False)

    def to_json(self) -> dict:
        return {
            "config": asdict(self.config),
            "errors": self.errors,
            "error_ratio": self.errors[-1] / self.errors[0],
            "seconds": self.seconds,
            "latent": [float(v) for v in self.latent],
        }


def sphere_scene(mi, bsdf: dict, size: int, integrator: str = "prb") -> dict:
    """A unit sphere seen by an orthographic camera on +z, lit by ``LIGHTS``."""
    scene = {
        "type": "scene",
        "integrator": {"type": integrator},
        "sensor": {
            "type": "orthographic",
            "to_world": mi.ScalarTransform4f().look_at(
                origin=[0, 0, 3], target=[0, 0, 0], up=[0, 1, 0]
            ),
            "film": {
                "type": "hdrfilm",
                "width": size,
                "height": size,
                "rfilter": {"type": "box"},
                "pixel_format": "rgb",
            },
            "sampler": {"type": "independent", "sample_count": 4},
        },
        "shape": {"type": "sphere", "bsdf": bsdf},
    }
    for i, (d, e) in enumerate(LIGHTS):
        scene[f"light{i}"] = {
            "type": "directional",
            "direction": list(d),
            "irradiance": {"type": "rgb", "value": e},
        }
    return scene


def rel_rmse(img: np.ndarray, target: np.ndarray) -> float:
    return float(np.sqrt(np.mean((img - target) ** 2) / np.mean(target**2)))


def recover_latent(cfg: InverseConfig, log=None) -> InverseRun:
    """Optimise the latent of ``cfg.start`` until the render matches ``cfg.target``."""
    import drjit as dr

    from training.formats import save_weights
    from training.importance.mitsuba_plugin import register
    from training.library import Library

    mi = register()
    if not dr.is_diff_v(mi.Float):
        raise ValueError(f"inverse rendering needs an _ad_ variant, not {mi.variant()!r}")
    t0 = time.perf_counter()
    with tempfile.TemporaryDirectory() as tmp:
        if cfg.target_from == "latent":
            bsdf = {"type": "nbrdf", "material": cfg.target}
        elif cfg.target_from == "network":
            path = Path(tmp) / f"{cfg.target}.nbrdf.json"
            save_weights(Library().load(cfg.target), path)
            bsdf = {"type": "nbrdf", "filename": str(path)}
        else:
            raise ValueError(f"target_from must be 'latent' or 'network', got {cfg.target_from!r}")
        target_scene = mi.load_dict(sphere_scene(mi, bsdf, cfg.size, "direct"))
        target = mi.render(target_scene, spp=cfg.target_spp, seed=10_000 + cfg.seed)
    target_np = np.array(target, np.float64)
    scene = mi.load_dict(sphere_scene(mi, {"type": "nbrdf", "material": cfg.start}, cfg.size))
    params = mi.traverse(scene)
    key = "shape.bsdf.latent"
    opt = mi.ad.Adam(lr=cfg.lr)
    opt[key] = params[key]
    params.update(opt)
    errors = []
    img = None
    for step in range(cfg.steps + 1):
        img = mi.render(scene, params, spp=cfg.spp, seed=cfg.seed * 1000 + step)
        errors.append(rel_rmse(np.array(img, np.float64), target_np))
        if log is not None:
            log(f"step {step:3d}  rel. RMSE {errors[-1]:.4f}")
        if step == cfg.steps:
            break
        dr.backward(dr.mean(dr.square(img - target), axis=None))
        opt.step()
        params.update(opt)
    return InverseRun(
        config=cfg,
        errors=errors,
        latent=np.array(opt[key], np.float32),
        seconds=time.perf_counter() - t0,
        image=np.array(img, np.float32),
        target_image=target_np.astype(np.float32),
    )
