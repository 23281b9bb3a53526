"""LOD entries of anisotropic materials: the analytic ``aniso-ggx`` truth as reference.

No measured anisotropic data exists here, so two analytic AnisoGGX materials (one strongly
anisotropic, one nearly isotropic; ``ANISO_MATERIALS``) are the ground truth. Per material, every
candidate is fitted to the truth and scored against its sphere renders (``training.lod.table``):

* the analytic isotropic fits (Blinn-Phong, GGX, Cook-Torrance with Lambert diffuse) on
  ``analytic_samples`` pairs of the isotropic set below;
* isotropic NBRDFs (``hd6`` input, phi_h dropped) of the table's widths and 21x21, on
  ``TableConfig.samples`` pairs with phi_h sampled uniformly (so the network sees the whole
  anisotropic truth and learns its best isotropic approximation; the table's reduced recipe);
* anisotropic NBRDFs (``hd6-aniso`` input, ``FitConfig(anisotropic=True)``) of the same widths on
  ``ANISO_FACTOR`` x as many pairs (the 5x of ``FitConfig.samples`` for anisotropic fits, scaled
  like the table's reduced recipe: 5 x 400 000), otherwise the same recipe.

The full network of such a material (the selector's fallback) is ``nbrdf-21x21-aniso``. The
selector decides from the measured losses whether the isotropic input is good enough.
"""

from __future__ import annotations

import dataclasses
import time
from typing import Any

import numpy as np

from training.brdf import BRDF
from training.lod.candidates import every_candidate, nbrdf_name
from training.lod.table import TableConfig, _load, _save, fit_analytic_and_score
from training.lod.views import ViewSet

ANISO_MATERIALS = {
    "aniso-ggx-strong": "aniso-ggx:alpha_x=0.05,alpha_y=0.4,kd=0.1/0.1/0.1,ks=0.5",
    "aniso-ggx-near-iso": "aniso-ggx:alpha_x=0.2,alpha_y=0.22,kd=0.1/0.1/0.1,ks=0.5",
}
"""LOD name -> analytic truth (``training.analytic`` spec): alpha_y / alpha_x = 8 and 1.1"""
ANISO_FACTOR = 5
"""anisotropic fits get this many times the isotropic pairs (``FitConfig.samples``: use 5x)"""
FULL_ANISO = nbrdf_name((21, 21), True)


@dataclasses.dataclass(frozen=True)
class _Mat:
    name: str
    spec: str


def _sets(brdf: BRDF, n: int, holdout: int, cfg: TableConfig, input_aniso: bool, what: str):
    """(train, held-out) with phi_h sampled uniformly; network input ``hd6-aniso`` or ``hd6``."""
    import torch

    from training.conventions import directions_to_network_input
    from training.fit.dataset import build_training_set

    out = []
    for k, sampling, seed in ((n, cfg.sampling, cfg.seed), (holdout, "rusinkiewicz", None)):
        s = build_training_set(
            brdf, k, sampling, cfg.seed + 1_000_003 if seed is None else seed, True, what=what
        )
        if not input_aniso:
            x = directions_to_network_input(s.wi, s.wo, False).astype(np.float32)
            s.x = torch.from_numpy(np.ascontiguousarray(x))
        out.append(s)
    return out[0], out[1]


def build_aniso(
    names: list[str],
    cfg: TableConfig,
    out,
    weights_out,
    command: str,
    specs: dict[str, str] | None = None,
) -> dict:
    """Fit, render and score every candidate of the anisotropic materials ``names``; merge
    into the table ``out`` (entries with ``reference`` 'analytic', ``anisotropic`` True)."""
    import torch
    from tqdm.auto import tqdm

    from training.fit.sources import open_source
    from training.fit.train import fit_sets

    specs = {**ANISO_MATERIALS, **(specs or {})}
    mats = [_Mat(n, specs[n]) for n in names]
    torch.set_num_threads(cfg.threads)
    t0 = time.perf_counter()
    truths = [open_source(m.spec) for m in mats]
    n_aniso = ANISO_FACTOR * cfg.samples
    iso_sets = [_sets(t.brdf, cfg.samples, cfg.holdout, cfg, False, t.name) for t in truths]
    ani_sets = [_sets(t.brdf, n_aniso, cfg.holdout, cfg, True, t.name) for t in truths]
    timing = {"id": time.time_ns(), "samples_s": round(time.perf_counter() - t0, 1)}
    models: list[dict[str, Any]] = [{} for _ in mats]
    fits: list[dict[str, dict]] = [{} for _ in mats]
    weights = dict(np.load(weights_out)) if weights_out.is_file() else {}
    for aniso, sets in ((False, iso_sets), (True, ani_sets)):
        for w in (*cfg.widths, 21):
            h = (w, w)
            name = nbrdf_name(h, aniso)
            fc = dataclasses.replace(
                cfg.fit_config(h), anisotropic=aniso, samples=n_aniso if aniso else cfg.samples
            )
            t1 = time.perf_counter()
            res = fit_sets([s[0] for s in sets], [s[1] for s in sets], fc, desc=f"fit {name}")
            timing[f"fit_{name}_s"] = round(time.perf_counter() - t1, 1)
            for j, m in enumerate(mats):
                models[j][name] = res.model(j).to_weights(name=m.name, source=m.spec)
                fits[j][name] = {
                    "fit": f"fit_sets to the analytic truth, {fc.samples} pairs, input "
                    + ("hd6-aniso" if aniso else "hd6 (phi_h sampled, dropped at the input)"),
                    "anisotropic": aniso,
                    "samples": fc.samples,
                    "heldout_loss": res.heldout_loss[j],
                    "heldout_eq1": res.heldout_eq1[j],
                    "best_epoch": res.best_epoch[j],
                }
                weights[f"{m.name}/{name}"] = res.flat[j].numpy().astype(np.float32)
    doc = _load(out)
    t1 = time.perf_counter()
    views = ViewSet(cfg.pixels, cfg.light_thetas_deg, cfg.env_samples)
    for j, m in enumerate(tqdm(mats, desc="analytic fits, render + score")):
        cands = fit_analytic_and_score(
            models[j], fits[j], iso_sets[j][0], truths[j].brdf, views, cfg
        )
        doc["materials"][m.name] = {
            "reference": "analytic",
            "reference_source": m.spec,
            "teacher_sha256": None,
            "reference_sha256": truths[j].sha256,
            "anisotropic": True,
            "full": FULL_ANISO,
            "aniso_samples": n_aniso,
            "run": timing["id"],
            "candidates": cands,
        }
        timing["analytic_render_score_s"] = round(time.perf_counter() - t1, 1)
        _save(doc, cfg, command, mats[: j + 1], timing, out, weights, weights_out)
    return doc


def report(table: dict, costs: dict, settings=None, warm: dict | None = None) -> dict:
    """Per anisotropic material: the best isotropic and anisotropic network loss per size, and
    the selector's choice (and its input) at each (pixels, budget) setting; with ``warm``
    (the warm cost model's costs) also the choice under that model (``choice_warm``)."""
    from training.lod.savings import SETTINGS
    from training.lod.selector import choose, losses_at

    out = {}
    for name, e in sorted(table["materials"].items()):
        if e.get("reference") != "analytic":
            continue
        sizes = sorted({int(s) for c in e["candidates"].values() for s in c["scores"]})
        per = {}
        for px in sizes:
            loss = {n: losses_at(c["scores"], px, "all")[0] for n, c in e["candidates"].items()}
            iso = {n: v for n, v in loss.items() if n.startswith("nbrdf") and "aniso" not in n}
            ani = {n: v for n, v in loss.items() if n.endswith("aniso")}
            ana = {n: v for n, v in loss.items() if not n.startswith("nbrdf")}
            per[str(px)] = {
                "losses": loss,
                "best_isotropic_nbrdf": min(iso.items(), key=lambda kv: kv[1], default=None),
                "best_anisotropic_nbrdf": min(ani.items(), key=lambda kv: kv[1], default=None),
                "best_analytic": min(ana.items(), key=lambda kv: kv[1], default=None),
            }
        picks = []
        for px, budget in settings or SETTINGS:
            r = choose(name, e, px, budget, "all", costs)
            picks.append(
                {
                    "pixels": px,
                    "budget": budget,
                    "choice": r["choice"]["candidate"],
                    "input": r["input"],
                    "ssim_loss": r["choice"].get("ssim_loss"),
                }
            )
            if warm is not None:
                rw = choose(name, e, px, budget, "all", warm)
                picks[-1].update(choice_warm=rw["choice"]["candidate"], input_warm=rw["input"])
        out[name] = {"spec": e["reference_source"], "sizes": per, "choices": picks}
    return out


def chart(rep: dict, table: dict, path) -> None:
    """Per anisotropic material: 1 - SSIM of the isotropic and anisotropic networks by width
    (and the best analytic fit) at each size."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    from training.lod.charts import FLOOR

    names = list(rep)
    fig, axes = plt.subplots(1, max(1, len(names)), figsize=(5.2 * max(1, len(names)), 4))
    axes = np.atleast_1d(axes)
    for ax, name in zip(axes, names):
        cands = table["materials"][name]["candidates"]
        known = every_candidate()
        widths = sorted({known[n].hidden[0] for n in cands if n in known and known[n].hidden})
        for k, (px, per) in enumerate(rep[name]["sizes"].items()):
            color = f"C{k}"
            for aniso, style in ((False, "s-"), (True, "o--")):
                ys = [per["losses"].get(nbrdf_name((w, w), aniso), np.nan) for w in widths]
                ax.plot(
                    widths,
                    [max(y, FLOOR) for y in ys],
                    style,
                    color=color,
                    ms=4,
                    mfc="none" if aniso else color,
                    label=f"{px} px " + ("hd6-aniso" if aniso else "hd6"),
                )
            best = per["best_analytic"]
            if best:
                ax.axhline(max(best[1], FLOOR), color=color, lw=0.7, ls=":")
        ax.set_yscale("log")
        ax.set_xticks(widths)
        ax.set_xlabel("hidden width w of the (w, w) network", fontsize=8)
        ax.set_ylabel("1 - SSIM vs the analytic truth", fontsize=8)
        ax.set_title(f"{name}\n{rep[name]['spec']}", fontsize=7)
        ax.tick_params(labelsize=7)
        ax.grid(True, which="both", alpha=0.2)
        ax.legend(fontsize=6, ncol=2)
    fig.suptitle(
        "Anisotropic truths: isotropic (filled, hd6) against anisotropic (hollow, hd6-aniso) "
        "networks; dotted: best analytic isotropic fit",
        fontsize=9,
    )
    fig.tight_layout()
    fig.savefig(path, dpi=100)
    plt.close(fig)


def write(table: dict, costs_doc, gl_doc, res) -> list:
    """``lod_aniso.json`` and ``lod_aniso.png`` when the table has anisotropic entries."""
    import json

    from training.formats.errors import atomic_write_text
    from training.lod.selector import candidate_costs

    rep = report(
        table, candidate_costs(costs_doc, gl_doc), warm=candidate_costs(costs_doc, gl_doc, "warm")
    )
    if not rep:
        return []
    pj, pp = res / "lod_aniso.json", res / "lod_aniso.png"
    doc = {
        "what": "anisotropic analytic truths: per size, every candidate's 1 - SSIM (worse of "
        "directional and environment) and the selector's choice at the savings settings",
        "aniso_factor": ANISO_FACTOR,
        "materials": rep,
        "command": "nbrdf bench",
    }
    atomic_write_text(pj, json.dumps(doc, indent=1) + "\n")
    chart(rep, table, pp)
    return [pj, pp]
