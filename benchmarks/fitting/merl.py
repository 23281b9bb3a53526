"""``nbrdf bench-fit merl``: the MERL-format proxy. Each released MERL NBRDF (the teacher) is
tabulated to a MERL ``.binary`` in a temporary folder, refitted from that file with the
recommended recipe, and the refit is scored against the teacher (goal: SSIM >= 0.995). The
teachers are the released MERL networks by default; ``teachers="rgl"`` or ``"nielsen"`` takes the
released networks of those databases instead, materials on which the recipe was not tuned.
``nbrdf bench-fit batch``: the same binaries fitted with ``fit-batch`` against one at a time,
with a fixed epoch count so both do the same work (materials per minute)."""

from __future__ import annotations

import dataclasses
import json
import tempfile
from collections.abc import Iterator, Sequence
from pathlib import Path

import numpy as np

from training.fit.config import FitConfig
from training.fit.run import machine

DEFAULT_MERL = (
    "blue-acrylic",
    "gold-metallic-paint",
    "chrome-steel",
    "white-fabric",
    "red-plastic",
    "pearl-paint",
    "nickel",
    "green-latex",
    "two-layer-gold",
    "black-obsidian",
    "alum-bronze",
    "pink-felt",
)


TEACHERS = ("merl", "rgl", "nielsen")
"""the released databases a proxy can take its teachers from (``data/nbrdf/<set>/NAME.h5``)"""


def teacher_names(data_dir: Path, teachers: str = "merl") -> list[str]:
    """Every released network of the set ``teachers`` under ``data_dir`` (sorted names)."""
    if teachers not in TEACHERS:
        raise ValueError(f"teachers must be one of {TEACHERS}, got {teachers!r}")
    folder = data_dir / "nbrdf" / teachers
    names = sorted(p.stem for p in folder.glob("*.h5"))
    if not names:
        raise ValueError(f"no released {teachers} networks in {folder}: run 'nbrdf data fetch'")
    return names


def teacher_path(name: str, data_dir: Path, teachers: str = "merl") -> Path:
    """``data_dir/nbrdf/<teachers>/NAME.h5``; a ValueError naming the set when it is missing."""
    path = data_dir / "nbrdf" / teachers / f"{name}.h5"
    if not path.is_file():
        raise ValueError(f"no released {teachers} network named {name!r} ({path} is missing)")
    return path


def tabulate(names, data_dir: Path, folder: Path, teachers: str = "merl") -> Iterator[Path]:
    """Write ``folder/NAME.binary`` from each released NBRDF of the set ``teachers``, one at a
    time (35 MB each)."""
    from training.formats import keras_h5, merl

    for name in names:
        teacher = keras_h5.read(teacher_path(name, data_dir, teachers))
        path = folder / f"{name}.binary"
        merl.MerlTable.tabulate(teacher.fr, name=name).write(path)
        yield path


def _proxy_doc(
    rows: dict,
    cfg: FitConfig,
    seeds: list[int],
    proto,
    teachers: str,
    command: str = "nbrdf bench-fit merl",
) -> dict:
    return {
        "command": command,
        "teachers": teachers,
        "materials": rows,
        "recipe": cfg.to_dict(),
        "seeds": seeds,
        "protocol": proto.__dict__,
        "tabulation": "reciprocal mean (f(wi, wo) + f(wo, wi)) / 2 at each bin",
        "machine": machine(),
        "summary": {
            "mean_ssim": float(np.mean([r["ssim"] for r in rows.values()])),
            "min_ssim": float(min(r["ssim"] for r in rows.values())),
            "all_at_least_0.995": all(r["ssim"] >= 0.995 for r in rows.values()),
            "n_at_least_0.995": sum(r["ssim"] >= 0.995 for r in rows.values()),
            "n_at_least_0.995_every_seed": sum(r["ssim_min"] >= 0.995 for r in rows.values()),
            "n": len(rows),
        },
    }


def resumed_rows(
    out: Path, cfg: FitConfig, seeds: list[int], proto, teachers: str = "merl"
) -> dict:
    """The rows already in ``out`` when it was written with the same teachers, recipe, seeds and
    protocol (``--resume``); an empty dict when ``out`` does not exist. A file made with other
    settings is refused rather than mixed in (files from before ``teachers`` existed are MERL)."""
    if not out.exists():
        return {}
    try:
        old = json.loads(out.read_text())
        rows = old["materials"]
    except (json.JSONDecodeError, KeyError, TypeError) as exc:
        raise ValueError(f"--resume: {out} is not a bench-fit merl result ({exc})") from None
    probe = {"x": {"ssim": 1.0, "ssim_min": 1.0}}
    fresh = json.loads(json.dumps(_proxy_doc(probe, cfg, seeds, proto, teachers)))
    old.setdefault("teachers", "merl")
    for key in ("teachers", "recipe", "seeds", "protocol", "tabulation"):
        if old.get(key) != fresh[key]:
            raise ValueError(
                f"--resume: {out} was made with a different {key}; "
                "give another --out or drop --resume to start over"
            )
    return rows


def chart(doc: dict, path: Path) -> None:
    """PNG of a proxy result: 1 - SSIM per material (log scale, sorted), the first seed as a dot
    and the spread over seeds as a bar, with the goal (SSIM 0.995) as a line."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    rows = sorted(doc["materials"].items(), key=lambda kv: kv[1]["ssim_min"])
    x = np.arange(len(rows))
    lo = np.array([1 - max(r["ssim_by_seed"].values()) for _, r in rows])
    hi = np.array([1 - r["ssim_min"] for _, r in rows])
    fig, ax = plt.subplots(figsize=(max(6.0, 0.12 * len(rows) + 3), 4.2))
    ax.vlines(x, np.maximum(lo, 1e-6), np.maximum(hi, 1e-6), color="0.6", lw=3)
    ax.plot(
        x,
        [max(1 - r["ssim"], 1e-6) for _, r in rows],
        "o",
        ms=3,
        label="seed " + str(doc["seeds"][0]),
    )
    ax.axhline(0.005, color="C3", ls="--", lw=1, label="goal: SSIM 0.995")
    ax.set_yscale("log")
    ax.set_ylabel("1 - SSIM vs teacher (log)")
    ax.set_xticks(x)
    ax.set_xticklabels([n for n, _ in rows], rotation=90, fontsize=6 if len(rows) > 20 else 8)
    s = doc["summary"]
    ax.set_title(
        f"MERL proxy, {doc.get('teachers', 'merl')} teachers (refit from the tabulated teacher): "
        f"{s['n_at_least_0.995_every_seed']} of "
        f"{s['n']}\nat SSIM >= 0.995 on every one of {len(doc['seeds'])} seed(s); bar: spread",
        fontsize=9,
    )
    ax.legend(fontsize=7)
    fig.tight_layout()
    fig.savefig(path, dpi=110)
    plt.close(fig)


def run_proxy(
    names,
    data_dir: Path,
    out: Path,
    proto,
    cfg: FitConfig,
    seeds: Sequence[int] = (0,),
    resume: bool = False,
    teachers: str = "merl",
    command: str = "nbrdf bench-fit merl",
) -> dict:
    """Tabulate, refit (once per seed in ``seeds``) and score each material of the released set
    ``teachers``; rows carry the first seed's scores plus ``ssim_by_seed`` (the refit is not
    equally stable everywhere). ``out`` is rewritten after every material; with ``resume`` the
    materials already in it (same teachers, recipe, seeds and protocol) are kept and skipped.
    ``command`` is recorded in ``out`` (the command line that made it)."""
    import torch

    from training.evaluate import evaluate, render_views
    from training.fit import fit_to_file
    from training.formats import keras_h5, load_weights

    torch.set_num_threads(cfg.threads)
    seeds = list(seeds) or [cfg.seed]
    for name in names:  # every name checked before the first fit
        teacher_path(name, data_dir, teachers)
    rows = resumed_rows(out, cfg, seeds, proto, teachers) if resume else {}
    todo = [n for n in names if n not in rows]
    if rows:
        print(f"resuming {out}: {len(rows)} done, {len(todo)} to go", flush=True)
    with tempfile.TemporaryDirectory() as tmp:
        for name, path in zip(todo, tabulate(todo, data_dir, Path(tmp), teachers)):
            teacher = keras_h5.read(teacher_path(name, data_dir, teachers))
            ref_views = render_views(teacher, proto)
            by_seed = {}
            for seed in seeds:
                run_cfg = dataclasses.replace(cfg, seed=seed)
                model_path = Path(tmp) / f"{name}.{seed}.nbrdf.json"
                rep = fit_to_file(str(path), model_path, run_cfg)
                s = evaluate(load_weights(model_path), teacher, proto, ref_views)["summary"]
                by_seed[seed] = {
                    "ssim": s["ssim"],
                    "ssim_directional": s["ssim_directional"],
                    "ssim_env": s["ssim_env"],
                    "mae": s["mae"],
                    "log_l1": s["log_l1"],
                    "fit_seconds": rep["seconds"],
                    "epochs": rep["epochs"],
                    "heldout_loss": rep["heldout_loss"],
                    "median_f_cos": rep["dim_rule"]["median_f_cos"],
                    "lr": rep["dim_rule"]["lr"],
                }
                print(
                    f"{name:24s} seed {seed} SSIM {s['ssim']:.4f} MAE {s['mae']:.5f} "
                    f"fit {rep['seconds']:.1f}s",
                    flush=True,
                )
            path.unlink()
            ssims = [r["ssim"] for r in by_seed.values()]
            rows[name] = {
                **by_seed[seeds[0]],
                "ssim_by_seed": {str(k): v["ssim"] for k, v in by_seed.items()},
                "ssim_min": float(min(ssims)),
                "ssim_median": float(np.median(ssims)),
            }
            doc = _proxy_doc(rows, cfg, seeds, proto, teachers, command)
            out.parent.mkdir(parents=True, exist_ok=True)
            out.write_text(json.dumps(doc, indent=1))
            chart(doc, out.with_suffix(".png"))
    return _proxy_doc(rows, cfg, seeds, proto, teachers, command)


def run_batch(names, data_dir: Path, out: Path, epochs: int, cfg: FitConfig) -> dict:
    from training.fit.run import sets_for
    from training.fit.sources import open_source
    from training.fit.train import fit_sets

    cfg = FitConfig(
        **{**cfg.to_dict(), "hidden": tuple(cfg.hidden), "max_epochs": epochs, "patience": None}
    )
    with tempfile.TemporaryDirectory() as tmp:
        srcs = [open_source(str(p)) for p in tabulate(names, data_dir, Path(tmp))]
        sets = [sets_for(s.brdf, cfg, s.spec) for s in srcs]
    one = [fit_sets([t], [h], cfg, desc=f"one {j}") for j, (t, h) in enumerate(sets)]
    t_one = sum(r.seconds for r in one)
    batch = fit_sets([t for t, _ in sets], [h for _, h in sets], cfg, desc="batch")
    doc = {
        "k": len(sets),
        "epochs": epochs,
        "recipe": cfg.to_dict(),
        "one_at_a_time_seconds": round(t_one, 2),
        "batch_seconds": round(batch.seconds, 2),
        "one_at_a_time_per_minute": 60 * len(sets) / t_one,
        "batch_per_minute": 60 * len(sets) / batch.seconds,
        "speedup": t_one / batch.seconds,
        "pairs_one": [len(t) for t, _ in sets],
        "pairs_batch": min(len(t) for t, _ in sets),
        "heldout_one": [r.heldout_loss[0] for r in one],
        "heldout_batch": batch.heldout_loss,
    }
    print(json.dumps({k: v for k, v in doc.items() if k != "recipe"}, indent=1))
    out.parent.mkdir(parents=True, exist_ok=True)
    out.write_text(json.dumps(doc, indent=1))
    return doc
