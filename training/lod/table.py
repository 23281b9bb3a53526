"""``nbrdf lod-table``: the per-material LOD candidate table.

For each material of a scene: the candidates of ``training.lod.candidates`` are fitted to the
teacher (the released 675-weight network) on the same samples (small networks: the fitting
engineer's ``fit_sets`` on the reduced ``TableConfig``, all materials of a call batched;
analytic models: ``training.baselines.fit_baseline``), then every candidate and the reference
are rendered on the sphere of ``training.render`` at each on-screen size in ``pixels`` under
the directional lights of the evaluation protocol and the procedural environment, and scored
with the protocol's display-space SSIM and MAE (``training.evaluate.image_metrics``).

The table (JSON) records the command, the configuration, the SHA-256 of every input and the
scores; the distilled weights go to an ``.npz`` beside it. Materials are merged into an
existing table, so a scene can be built in several short runs.
"""

from __future__ import annotations

import dataclasses
import json
import time
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from training.fit.sampling import Sampling
from training.lod.candidates import ANALYTIC, DISTILLED_WIDTHS, FULL, nbrdf_name
from training.lod.scene import SceneMaterial
from training.lod.views import ViewSet

LIGHTINGS = ("directional", "environment")


@dataclass(frozen=True)
class TableConfig:
    pixels: tuple[int, ...] = (32, 64, 128, 256)
    """on-screen sphere diameters (image edge, pixels) at which candidates are scored"""
    light_thetas_deg: tuple[float, ...] = (0.0, 30.0, 60.0, 80.0)
    """directional lights of the 'directional' lighting (scores averaged over them)"""
    env_samples: int = 16
    """cosine-weighted samples per pixel of the 'environment' lighting (same for every model)"""
    widths: tuple[int, ...] = DISTILLED_WIDTHS
    """hidden widths w of the distilled (w, w) networks"""
    samples: int = 400_000
    """distillation pairs per material"""
    sampling: Sampling = "rusinkiewicz"
    """sampling of the teacher: Rusinkiewicz angles catch the specular peaks of the glossy
    teachers (16x16 on cc_ibiza_sunset_rgb at 64 px: 1 - SSIM env 0.040 against 0.084 with
    'hemisphere', at 100 000 pairs x 12 epochs)"""
    straight_through: bool = True
    """gradients through the output clamp (``FitConfig.straight_through``): without it an
    output channel that starts or becomes negative everywhere stays at f = 0"""
    holdout: int = 20_000
    """held-out pairs for early stopping of the distillation"""
    max_epochs: int = 20
    """distillation epochs (one-cycle schedule)"""
    batch_size: int = 1024
    """pairs per Adam step"""
    lr: float = 2e-3
    """peak learning rate of the distillation"""
    analytic_samples: int = 8_000
    """pairs the analytic models are fitted on (a subset of the distillation set)"""
    analytic_steps: int = 80
    """Adam steps per start of each analytic fit (then L-BFGS on the best start)"""
    seed: int = 0
    """seeds samples, inits and batch order"""
    threads: int = 1
    """torch threads: 1, because on the shared 2-core machine two threads stalled each other
    (a batched 8x8 step took 550 ms with 2 threads against 35 ms with 1, measured under load)"""

    def fit_config(self, hidden: tuple[int, ...]):
        from training.fit.config import FitConfig

        return FitConfig(
            hidden=hidden,
            sampling=self.sampling,
            straight_through=self.straight_through,
            samples=self.samples,
            holdout=self.holdout,
            max_epochs=self.max_epochs,
            batch_size=self.batch_size,
            lr=self.lr,
            schedule="onecycle",
            patience=None,
            # the reduced recipe the shipped table is made with, pinned here so that it does
            # not follow the defaults of nbrdf fit
            init="torch",
            adam_beta2=0.999,
            haze_eps=1e-3,
            haze_weight=2.0,
            revive_until=None,
            seed=self.seed,
            progress=True,
            threads=self.threads,
        )


def score(model: dict, ref: dict) -> dict[str, dict[str, dict[str, float]]]:
    """Renders of ``ViewSet.render`` -> pixels -> lighting -> {ssim, mae} (means over the views)."""
    from training.evaluate.protocol import image_metrics

    out = {}
    for px, views in ref.items():
        m = {v: image_metrics(model[px][v], views[v]) for v in views}
        dirs = [x for v, x in m.items() if v.startswith("dir_")]
        out[str(px)] = {
            "directional": {k: float(np.mean([x[k] for x in dirs])) for k in ("ssim", "mae")},
            "environment": {k: float(m["env"][k]) for k in ("ssim", "mae")},
        }
    return out


def _load(path: Path) -> dict:
    return json.loads(path.read_text()) if path.is_file() else {"materials": {}}


def _save(doc, cfg, command, done, timing, out: Path, weights: dict, weights_out: Path) -> None:
    """Write the table so far (after every material: an interrupted run keeps its work)."""
    from training.formats.errors import atomic_write_text

    runs = [r for r in doc.get("runs", []) if r.get("id") != timing["id"]]
    runs.append(
        {
            "id": timing["id"],
            "command": command,
            "materials": [m.name for m in done],
            "timing_s": {k: v for k, v in timing.items() if k != "id"},
            "config": dataclasses.asdict(cfg),
            "date": time.strftime("%Y-%m-%dT%H:%M:%SZ", time.gmtime()),
        }
    )
    doc["runs"] = runs
    doc["config"] = dataclasses.asdict(cfg)
    doc["fit_config"] = {
        k: v for k, v in cfg.fit_config((21, 21)).to_dict().items() if k not in ("hidden", "extra")
    }
    doc["lightings"] = list(LIGHTINGS)
    doc["metric"] = (
        "display-space SSIM / MAE (training.evaluate.image_metrics) of the "
        "candidate's sphere render against the reference's, per pixel size"
    )
    out.parent.mkdir(parents=True, exist_ok=True)
    np.savez_compressed(weights_out, **weights)
    atomic_write_text(out, json.dumps(doc, indent=1) + "\n")


def fit_analytic_and_score(
    models: dict, fits: dict, train, reference, views: ViewSet, cfg: TableConfig
) -> dict:
    """Add the analytic fits (on ``train``, a TrainingSet) to one material's ``models`` /
    ``fits``, then render and score every candidate against ``reference`` (a BRDF, or the name
    of one of ``models``, rendered after the fits). Returns the table row's candidates."""
    from training.baselines import fit_baseline

    for a in ANALYTIC:
        fb, rep = fit_baseline(a, train, cfg.analytic_samples, cfg.analytic_steps, seed=cfg.seed)
        models[a] = fb
        fits[a] = {k: rep[k] for k in ("loss", "params", "start_losses", "failed_starts")}
    ref_views = views.render(models[reference] if isinstance(reference, str) else reference)
    return {
        name: {**fits[name], "scores": score(views.render(brdf), ref_views)}
        for name, brdf in models.items()
    }


def build(
    scene: list[SceneMaterial],
    cfg: TableConfig,
    out: Path,
    weights_out: Path,
    command: str,
    data_dir=None,
) -> dict:
    """Fit, render and score every candidate of every material in ``scene``; merge into ``out``."""
    import torch
    from tqdm.auto import tqdm

    from training.fit.run import sets_for
    from training.fit.sources import open_source
    from training.fit.train import fit_sets

    torch.set_num_threads(cfg.threads)
    t0 = time.perf_counter()
    teachers = [open_source(m.name, data_dir) for m in scene]
    refs = [
        t if m.reference_kind == "teacher" else open_source(m.reference, data_dir)
        for m, t in zip(scene, teachers)
    ]
    base_cfg = cfg.fit_config((21, 21))
    sets = [sets_for(t.brdf, base_cfg, t.spec) for t in tqdm(teachers, desc="teacher samples")]
    trains, helds = [s[0] for s in sets], [s[1] for s in sets]
    timing = {"id": time.time_ns(), "samples_s": round(time.perf_counter() - t0, 1)}
    from training.library import Library

    lib = Library(data_dir)
    models: list[dict[str, Any]] = [{FULL: lib.load(m.name)} for m in scene]
    fits: list[dict[str, dict]] = [{FULL: {"fit": "released network (the teacher)"}} for _ in scene]
    weights = dict(np.load(weights_out)) if weights_out.is_file() else {}
    for w in cfg.widths:
        h = (w, w)
        t1 = time.perf_counter()
        res = fit_sets(trains, helds, cfg.fit_config(h), desc=f"distil {nbrdf_name(h)}")
        timing[f"distil_{nbrdf_name(h)}_s"] = round(time.perf_counter() - t1, 1)
        for j, m in enumerate(scene):
            models[j][nbrdf_name(h)] = res.model(j).to_weights(name=m.name)
            fits[j][nbrdf_name(h)] = {
                "heldout_loss": res.heldout_loss[j],
                "heldout_eq1": getattr(res, "heldout_eq1", res.heldout_loss)[j],
                "best_epoch": res.best_epoch[j],
            }
            weights[f"{m.name}/{nbrdf_name(h)}"] = res.flat[j].numpy().astype(np.float32)
    doc = _load(out)
    t1 = time.perf_counter()
    views = ViewSet(cfg.pixels, cfg.light_thetas_deg, cfg.env_samples)
    for j, m in enumerate(tqdm(scene, desc="analytic fits, render + score")):
        ref = FULL if m.reference_kind == "teacher" else refs[j].brdf
        cands = fit_analytic_and_score(models[j], fits[j], trains[j], ref, views, cfg)
        doc["materials"][m.name] = {
            "reference": m.reference_kind,
            "reference_source": m.reference if m.reference_kind != "teacher" else m.name,
            "teacher_sha256": teachers[j].sha256,
            "reference_sha256": refs[j].sha256,
            "anisotropic": False,
            "run": timing["id"],
            "candidates": cands,
        }
        timing["analytic_render_score_s"] = round(time.perf_counter() - t1, 1)
        _save(doc, cfg, command, scene[: j + 1], timing, out, weights, weights_out)
    return doc
